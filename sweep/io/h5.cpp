// The HDF5 wrappers (see h5.hpp): handles, errors, dataspaces, types, attributes and
// the attributes of any object. Datasets, groups and files: h5_data.cpp.
#include "sweep/io/h5.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "sweep/io/h5_types.hpp"

namespace vibroshear::h5 {

namespace {

// H5Ewalk2's callback: keeps the innermost message of HDF5's error stack (its first).
herr_t innermost_message(unsigned n, const H5E_error2_t* error, void* data) {
    if (n == 0 && error != nullptr && error->desc != nullptr) {
        *static_cast<std::string*>(data) = error->desc;
    }
    return 0;
}

// An integer as the signed type S or the unsigned type U of its stored size.
template <class S, class U> void store_as(void* out, H5T_sign_t sign, std::int64_t value) {
    if (sign == H5T_SGN_NONE) { const auto v = static_cast<U>(value); std::memcpy(out, &v, sizeof v); }
    else { const auto v = static_cast<S>(value); std::memcpy(out, &v, sizeof v); }
}

template <class S, class U> std::int64_t load_as(const void* in, H5T_sign_t sign) {
    if (sign == H5T_SGN_NONE) { U v; std::memcpy(&v, in, sizeof v); return static_cast<std::int64_t>(v); }
    S v;
    std::memcpy(&v, in, sizeof v);
    return v;
}

}  // namespace

namespace detail {

void store_integer(void* out, std::size_t size, H5T_sign_t sign, std::int64_t value) {
    if (size == 1) store_as<std::int8_t, std::uint8_t>(out, sign, value);
    else if (size == 2) store_as<std::int16_t, std::uint16_t>(out, sign, value);
    else if (size == 4) store_as<std::int32_t, std::uint32_t>(out, sign, value);
    else std::memcpy(out, &value, 8);
}

std::int64_t load_integer(const void* in, std::size_t size, H5T_sign_t sign) {
    if (size == 1) return load_as<std::int8_t, std::uint8_t>(in, sign);
    if (size == 2) return load_as<std::int16_t, std::uint16_t>(in, sign);
    if (size == 4) return load_as<std::int32_t, std::uint32_t>(in, sign);
    std::int64_t v;
    std::memcpy(&v, in, 8);
    return v;
}

Datatype string_memory_type(hid_t type, const std::string& where) {
    if (H5Tget_class(type) != H5T_STRING) fail(where + " is not a string");
    return Datatype(Handle(check_id(H5Tget_native_type(type, H5T_DIR_ASCEND), "string type of " + where), H5Tclose));
}

std::vector<std::string> split_fixed(const std::vector<char>& buffer, std::size_t width, std::size_t n) {
    std::vector<std::string> out;
    out.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
        const char* s = buffer.data() + i * width;
        out.emplace_back(s, strnlen(s, width));
    }
    return out;
}

}  // namespace detail

using namespace detail;

Handle& Handle::operator=(Handle&& other) noexcept {
    if (this != &other) {
        reset();
        id_ = std::exchange(other.id_, H5I_INVALID_HID);
        closer_ = other.closer_;
    }
    return *this;
}

void Handle::reset() noexcept {
    if (id_ >= 0 && closer_ != nullptr) closer_(id_);
    id_ = H5I_INVALID_HID;
}

void fail(const std::string& what) {
    std::string detail;
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_message, &detail);
    H5Eclear2(H5E_DEFAULT);
    throw std::runtime_error(detail.empty() ? what : what + ": " + detail);
}

hid_t check_id(hid_t id, const std::string& what) {
    if (id < 0) fail(what);
    return id;
}

void check_status(herr_t status, const std::string& what) {
    if (status < 0) fail(what);
}

void quiet_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

std::int64_t open_object_count() {
    return static_cast<std::int64_t>(H5Fget_obj_count(static_cast<hid_t>(H5F_OBJ_ALL), H5F_OBJ_ALL));
}

// ---- Dataspace, Datatype, EnumType ----

Dataspace Dataspace::scalar() {
    return Dataspace(Handle(check_id(H5Screate(H5S_SCALAR), "cannot create a scalar dataspace"), H5Sclose));
}

Dataspace Dataspace::simple(const std::vector<hsize_t>& dims) {
    if (dims.empty()) return scalar();
    hid_t id = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    return Dataspace(Handle(check_id(id, "cannot create a dataspace"), H5Sclose));
}

std::vector<hsize_t> Dataspace::dims() const {
    int rank = H5Sget_simple_extent_ndims(id());
    if (rank < 0) fail("cannot read the rank of a dataspace");
    std::vector<hsize_t> d(static_cast<std::size_t>(rank));
    if (rank > 0) check_status(H5Sget_simple_extent_dims(id(), d.data(), nullptr), "cannot read a dataspace");
    return d;
}

hsize_t Dataspace::size() const {
    hssize_t n = H5Sget_simple_extent_npoints(id());
    if (n < 0) fail("cannot count the elements of a dataspace");
    return static_cast<hsize_t>(n);
}

std::string_view EnumType::name_of(std::int64_t value) const {
    for (const auto& [name, v] : members)
        if (v == value) return name;
    return {};
}

Datatype Datatype::utf8_variable() {
    Datatype t(Handle(check_id(H5Tcopy(H5T_C_S1), "cannot create a string type"), H5Tclose));
    check_status(H5Tset_size(t.id(), H5T_VARIABLE), "cannot create a string type");
    check_status(H5Tset_cset(t.id(), H5T_CSET_UTF8), "cannot create a string type");
    return t;
}

Datatype Datatype::utf8_fixed(std::size_t width) {
    Datatype t(Handle(check_id(H5Tcopy(H5T_C_S1), "cannot create a string type"), H5Tclose));
    check_status(H5Tset_size(t.id(), width == 0 ? 1 : width), "cannot create a string type");
    check_status(H5Tset_strpad(t.id(), H5T_STR_NULLPAD), "cannot create a string type");
    check_status(H5Tset_cset(t.id(), H5T_CSET_UTF8), "cannot create a string type");
    return t;
}

Datatype Datatype::enumeration(const EnumType& type, hid_t base) {
    Datatype t(Handle(check_id(H5Tenum_create(base), "cannot create an enum type"), H5Tclose));
    const std::size_t size = H5Tget_size(base);
    const H5T_sign_t sign = H5Tget_sign(base);
    for (const auto& [name, value] : type.members) {
        alignas(8) unsigned char buffer[8] = {};
        store_integer(buffer, size, sign, value);
        check_status(H5Tenum_insert(t.id(), name.c_str(), buffer), "cannot add enum member " + name);
    }
    return t;
}

// ---- Attribute ----

Dataspace Attribute::space() const {
    return Dataspace(Handle(check_id(H5Aget_space(id()), "cannot read the dataspace of " + where_), H5Sclose));
}

template <class T> std::vector<T> Attribute::read() const {
    std::vector<T> values(space().size());
    check_status(H5Aread(id(), memory_type<T>(), values.data()), "cannot read attribute " + where_);
    return values;
}

std::string Attribute::read_string() const {
    Handle file(check_id(H5Aget_type(id()), "cannot read the type of " + where_), H5Tclose);
    Datatype memory = string_memory_type(file.get(), "attribute " + where_);
    if (space().size() != 1) fail("attribute " + where_ + " is not a single string");
    if (H5Tis_variable_str(memory.id()) > 0) {
        char* text = nullptr;
        check_status(H5Aread(id(), memory.id(), &text), "cannot read attribute " + where_);
        std::string out = text != nullptr ? text : "";
        H5free_memory(text);
        return out;
    }
    const std::size_t width = H5Tget_size(memory.id());
    std::vector<char> buffer(width);
    check_status(H5Aread(id(), memory.id(), buffer.data()), "cannot read attribute " + where_);
    return split_fixed(buffer, width, 1).front();
}

// ---- Object ----

std::string Object::where() const { return file_ + ":" + path_; }

std::string Object::child_path(const std::string& name) const {
    return path_ == "/" ? "/" + name : path_ + "/" + name;
}

bool Object::has_attribute(const std::string& name) const {
    htri_t r = H5Aexists(id(), name.c_str());
    if (r < 0) fail("cannot look for attribute " + name + " of " + where());
    return r > 0;
}

std::vector<std::string> Object::attribute_names() const {
    std::vector<std::string> names;
    hsize_t index = 0;
    auto collect = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->emplace_back(name);
        return 0;
    };
    check_status(H5Aiterate2(id(), H5_INDEX_NAME, H5_ITER_INC, &index, collect, &names),
                 "cannot list the attributes of " + where());
    return names;
}

void Object::write_attribute_raw(const std::string& name, const Datatype& type, const Dataspace& space,
                                 const void* data) {
    const std::string what = "cannot write attribute " + name + " of " + where();
    if (has_attribute(name)) check_status(H5Adelete(id(), name.c_str()), what);
    Handle attr(check_id(H5Acreate2(id(), name.c_str(), type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT), what),
                H5Aclose);
    check_status(H5Awrite(attr.get(), type.id(), data), what);
}

void Object::write_attribute(const std::string& name, double value) {
    write_attribute_raw(name, Datatype::borrowed(H5T_NATIVE_DOUBLE), Dataspace::scalar(), &value);
}

void Object::write_attribute(const std::string& name, std::int64_t value) {
    write_attribute_raw(name, Datatype::borrowed(H5T_NATIVE_INT64), Dataspace::scalar(), &value);
}

void Object::write_attribute(const std::string& name, std::uint64_t value) {
    write_attribute_raw(name, Datatype::borrowed(H5T_NATIVE_UINT64), Dataspace::scalar(), &value);
}

void Object::write_attribute(const std::string& name, std::string_view value) {
    const std::string text(value);
    const char* pointer = text.c_str();
    write_attribute_raw(name, Datatype::utf8_variable(), Dataspace::scalar(), &pointer);
}

void Object::write_attribute(const std::string& name, std::span<const std::int8_t> values) {
    write_attribute_raw(name, Datatype::borrowed(H5T_NATIVE_INT8), Dataspace::simple({values.size()}), values.data());
}

void Object::write_attribute(const std::string& name, std::span<const double> values) {
    write_attribute_raw(name, Datatype::borrowed(H5T_NATIVE_DOUBLE), Dataspace::simple({values.size()}),
                        values.data());
}

Attribute Object::open_attribute(const std::string& name) const {
    const std::string at = where() + "@" + name;
    if (!has_attribute(name)) throw std::runtime_error("missing attribute " + at);
    return Attribute(Handle(check_id(H5Aopen(id(), name.c_str(), H5P_DEFAULT), "cannot open attribute " + at), H5Aclose),
                     at);
}

template <class T> T Object::attribute(const std::string& name) const {
    Attribute attr = open_attribute(name);
    std::vector<T> values = attr.read<T>();
    if (values.size() != 1) throw std::runtime_error("attribute " + attr.where() + " is not a single value");
    return values.front();
}

std::string Object::string_attribute(const std::string& name) const { return open_attribute(name).read_string(); }

// ---- explicit instantiations ----

template std::vector<double> Attribute::read<double>() const;
template std::vector<std::int64_t> Attribute::read<std::int64_t>() const;
template std::vector<std::uint64_t> Attribute::read<std::uint64_t>() const;
template std::vector<std::int8_t> Attribute::read<std::int8_t>() const;
template double Object::attribute<double>(const std::string&) const;
template std::int64_t Object::attribute<std::int64_t>(const std::string&) const;
template std::uint64_t Object::attribute<std::uint64_t>(const std::string&) const;

}  // namespace vibroshear::h5
