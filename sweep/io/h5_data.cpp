// The HDF5 wrappers (see h5.hpp): datasets (numbers, strings, enums, dimension scales),
// groups and files (on disk or in memory).
#include "sweep/io/h5.hpp"

#include <H5DSpublic.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "sweep/io/h5_types.hpp"

namespace vibroshear::h5 {

using namespace detail;

// ---- Dataset ----

Dataspace Dataset::space() const {
    return Dataspace(Handle(check_id(H5Dget_space(id()), "cannot read the dataspace of " + where()), H5Sclose));
}

std::vector<hsize_t> Dataset::dims() const { return space().dims(); }

H5T_class_t Dataset::type_class() const {
    Handle type(check_id(H5Dget_type(id()), "cannot read the type of " + where()), H5Tclose);
    return H5Tget_class(type.get());
}

bool Dataset::is_unsigned() const {
    Handle type(check_id(H5Dget_type(id()), "cannot read the type of " + where()), H5Tclose);
    return H5Tget_class(type.get()) == H5T_INTEGER && H5Tget_sign(type.get()) == H5T_SGN_NONE;
}

bool Dataset::is_variable_string() const {
    Handle type(check_id(H5Dget_type(id()), "cannot read the type of " + where()), H5Tclose);
    return H5Tget_class(type.get()) == H5T_STRING && H5Tis_variable_str(type.get()) > 0;
}

template <class T> std::vector<T> Dataset::read() const {
    const H5T_class_t cls = type_class();
    if (cls != H5T_INTEGER && cls != H5T_FLOAT) throw std::runtime_error(where() + " is not a numeric dataset");
    std::vector<T> values(space().size());
    if (!values.empty())
        check_status(H5Dread(id(), memory_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
                     "cannot read dataset " + where());
    return values;
}

std::vector<std::string> Dataset::read_strings() const {
    Handle file(check_id(H5Dget_type(id()), "cannot read the type of " + where()), H5Tclose);
    Datatype memory = string_memory_type(file.get(), "dataset " + where());
    Dataspace sp = space();
    const std::size_t n = sp.size();
    if (n == 0) return {};
    if (H5Tis_variable_str(memory.id()) > 0) {
        std::vector<char*> pointers(n, nullptr);
        check_status(H5Dread(id(), memory.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, pointers.data()),
                     "cannot read dataset " + where());
        std::vector<std::string> out;
        out.reserve(n);
        for (char* p : pointers) out.emplace_back(p != nullptr ? p : "");
        H5Dvlen_reclaim(memory.id(), sp.id(), H5P_DEFAULT, pointers.data());
        return out;
    }
    const std::size_t width = H5Tget_size(memory.id());
    std::vector<char> buffer(width * n);
    check_status(H5Dread(id(), memory.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()),
                 "cannot read dataset " + where());
    return split_fixed(buffer, width, n);
}

EnumType Dataset::enum_type() const {
    Handle file(check_id(H5Dget_type(id()), "cannot read the type of " + where()), H5Tclose);
    if (H5Tget_class(file.get()) != H5T_ENUM) throw std::runtime_error(where() + " is not an enum dataset");
    Handle native(check_id(H5Tget_native_type(file.get(), H5T_DIR_ASCEND), "cannot read the type of " + where()),
                  H5Tclose);
    Handle base(check_id(H5Tget_super(native.get()), "cannot read the type of " + where()), H5Tclose);
    const std::size_t size = H5Tget_size(base.get());
    const H5T_sign_t sign = H5Tget_sign(base.get());
    const int n = H5Tget_nmembers(native.get());
    if (n < 0) fail("cannot read the members of enum " + where());
    EnumType type;
    for (unsigned i = 0; i < static_cast<unsigned>(n); ++i) {
        char* name = H5Tget_member_name(native.get(), i);
        if (name == nullptr) fail("cannot read the members of enum " + where());
        std::string member(name);
        H5free_memory(name);
        alignas(8) unsigned char buffer[8] = {};
        check_status(H5Tget_member_value(native.get(), i, buffer), "cannot read the members of enum " + where());
        type.members.emplace_back(std::move(member), load_integer(buffer, size, sign));
    }
    return type;
}

std::vector<std::int64_t> Dataset::read_enum() const {
    Datatype memory = Datatype::enumeration(enum_type(), H5T_NATIVE_INT64);
    std::vector<std::int64_t> values(space().size());
    if (!values.empty())
        check_status(H5Dread(id(), memory.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
                     "cannot read dataset " + where());
    return values;
}

void Dataset::make_scale(const std::string& name) {
    check_status(H5DSset_scale(id(), name.c_str()), "cannot make " + where() + " a dimension scale");
}

void Dataset::attach_scale(const Dataset& scale, unsigned dim) {
    check_status(H5DSattach_scale(id(), scale.id(), dim),
                 "cannot attach scale " + scale.path() + " to dimension " + std::to_string(dim) + " of " + where());
}

bool Dataset::is_scale() const {
    htri_t r = H5DSis_scale(id());
    if (r < 0) fail("cannot tell whether " + where() + " is a dimension scale");
    return r > 0;
}

bool Dataset::is_attached(const Dataset& scale, unsigned dim) const {
    htri_t r = H5DSis_attached(id(), scale.id(), dim);
    if (r < 0) fail("cannot tell whether " + scale.path() + " is attached to " + where());
    return r > 0;
}

// ---- Location ----

namespace {

Handle group_creation_properties(const std::string& what) {
    Handle gcpl(check_id(H5Pcreate(H5P_GROUP_CREATE), what), H5Pclose);
    check_status(H5Pset_link_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED), what);
    return gcpl;
}

#if H5_VERSION_GE(1, 12, 0)
using LinkInfo = H5L_info2_t;
#else
using LinkInfo = H5L_info_t;
#endif

herr_t collect_name(hid_t, const char* name, const LinkInfo*, void* data) {
    static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    return 0;
}

}  // namespace

Group Location::create_group(const std::string& name) {
    const std::string path = child_path(name);
    const std::string what = "cannot create group " + path + " in " + file();
    Handle gcpl = group_creation_properties(what);
    return Group(Handle(check_id(H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), what), H5Gclose),
                 file(), path);
}

Group Location::open_group(const std::string& name) const {
    const std::string path = child_path(name);
    if (!is_group(name)) throw std::runtime_error("missing group " + file() + ":" + path);
    return Group(Handle(check_id(H5Gopen2(id(), name.c_str(), H5P_DEFAULT), "cannot open group " + file() + ":" + path),
                        H5Gclose),
                 file(), path);
}

Dataset Location::open_dataset(const std::string& name) const {
    const std::string path = child_path(name);
    if (!is_dataset(name)) throw std::runtime_error("missing dataset " + file() + ":" + path);
    return Dataset(Handle(check_id(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), "cannot open dataset " + file() + ":" + path),
                          H5Dclose),
                   file(), path);
}

bool Location::exists(const std::string& name) const {
    htri_t r = H5Lexists(id(), name.c_str(), H5P_DEFAULT);
    if (r < 0) fail("cannot look for " + child_path(name) + " in " + file());
    return r > 0;
}

H5I_type_t Location::child_type(const std::string& name) const {
    if (!exists(name)) return H5I_BADID;
    Handle object(check_id(H5Oopen(id(), name.c_str(), H5P_DEFAULT), "cannot open " + file() + ":" + child_path(name)),
                  H5Oclose);
    return H5Iget_type(object.get());
}

bool Location::is_group(const std::string& name) const { return child_type(name) == H5I_GROUP; }
bool Location::is_dataset(const std::string& name) const { return child_type(name) == H5I_DATASET; }

std::vector<std::string> Location::members() const {
    std::vector<std::string> names;
    hsize_t index = 0;
    if (H5Literate(id(), H5_INDEX_CRT_ORDER, H5_ITER_INC, &index, collect_name, &names) < 0) {
        H5Eclear2(H5E_DEFAULT);  // creation order not tracked: fall back to names
        names.clear();
        index = 0;
        check_status(H5Literate(id(), H5_INDEX_NAME, H5_ITER_INC, &index, collect_name, &names),
                     "cannot list the members of " + where());
    }
    return names;
}

Dataset Location::create_dataset(const std::string& name, const Datatype& type, const Dataspace& space) {
    const std::string path = child_path(name);
    hid_t d = H5Dcreate2(id(), name.c_str(), type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    return Dataset(Handle(check_id(d, "cannot create dataset " + file() + ":" + path), H5Dclose), file(), path);
}

template <Element T>
Dataset Location::write(const std::string& name, std::span<const T> data, const std::vector<hsize_t>& dims) {
    hsize_t count = 1;
    for (hsize_t d : dims) count *= d;
    if (count != data.size())
        throw std::runtime_error("dataset " + file() + ":" + child_path(name) + ": shape does not match " +
                                 std::to_string(data.size()) + " values");
    Dataset ds = create_dataset(name, Datatype::borrowed(file_type<T>()), Dataspace::simple(dims));
    if (count > 0)
        check_status(H5Dwrite(ds.id(), memory_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()),
                     "cannot write dataset " + ds.where());
    return ds;
}

Dataset Location::write_strings(const std::string& name, const std::vector<std::string>& values, StringLayout layout) {
    if (layout == StringLayout::variable) {
        Datatype type = Datatype::utf8_variable();
        Dataset ds = create_dataset(name, type, Dataspace::simple({values.size()}));
        std::vector<const char*> pointers;
        pointers.reserve(values.size());
        for (const auto& v : values) pointers.push_back(v.c_str());
        if (!values.empty())
            check_status(H5Dwrite(ds.id(), type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, pointers.data()),
                         "cannot write dataset " + ds.where());
        return ds;
    }
    std::size_t width = 1;
    for (const auto& v : values) width = std::max(width, v.size());
    Datatype type = Datatype::utf8_fixed(width);
    Dataset ds = create_dataset(name, type, Dataspace::simple({values.size()}));
    std::vector<char> buffer(width * values.size(), '\0');
    for (std::size_t i = 0; i < values.size(); ++i) std::memcpy(buffer.data() + i * width, values[i].data(), values[i].size());
    if (!values.empty())
        check_status(H5Dwrite(ds.id(), type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()),
                     "cannot write dataset " + ds.where());
    return ds;
}

Dataset Location::write_enum(const std::string& name, std::span<const std::int8_t> values, const EnumType& type) {
    for (std::int8_t v : values)
        if (type.name_of(v).empty())
            throw std::runtime_error("dataset " + file() + ":" + child_path(name) + ": " + std::to_string(v) +
                                     " is not a value of its enum");
    Datatype stored = Datatype::enumeration(type, H5T_STD_I8LE);
    Datatype memory = Datatype::enumeration(type, H5T_NATIVE_INT8);
    Dataset ds = create_dataset(name, stored, Dataspace::simple({values.size()}));
    if (!values.empty())
        check_status(H5Dwrite(ds.id(), memory.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
                     "cannot write dataset " + ds.where());
    return ds;
}

// ---- File ----

File File::create(const std::filesystem::path& path) {
    quiet_errors();
    const std::string name = path.string();
    const std::string what = "cannot create HDF5 file " + name;
    Handle fcpl(check_id(H5Pcreate(H5P_FILE_CREATE), what), H5Pclose);
    check_status(H5Pset_link_creation_order(fcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED), what);
    return File(Handle(check_id(H5Fcreate(name.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT), what), H5Fclose), name);
}

File File::open_read(const std::filesystem::path& path) {
    quiet_errors();
    const std::string name = path.string();
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw std::runtime_error("cannot open HDF5 file " + name + ": no such file");
    if (H5Fis_hdf5(name.c_str()) <= 0) {
        H5Eclear2(H5E_DEFAULT);
        throw std::runtime_error("cannot open " + name + ": not an HDF5 file");
    }
    return File(Handle(check_id(H5Fopen(name.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "cannot open HDF5 file " + name),
                       H5Fclose),
                name);
}

File File::create_in_memory(const std::string& name) {
    quiet_errors();
    const std::string what = "cannot create the in-memory HDF5 file " + name;
    Handle fcpl(check_id(H5Pcreate(H5P_FILE_CREATE), what), H5Pclose);
    check_status(H5Pset_link_creation_order(fcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED), what);
    Handle fapl(check_id(H5Pcreate(H5P_FILE_ACCESS), what), H5Pclose);
    check_status(H5Pset_fapl_core(fapl.get(), 64 * 1024, false), what);
    return File(Handle(check_id(H5Fcreate(name.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get()), what), H5Fclose), name);
}

std::string File::image() {
    flush();
    const ssize_t n = H5Fget_file_image(id(), nullptr, 0);
    if (n < 0) fail("cannot take the image of " + file());
    std::string bytes(static_cast<std::size_t>(n), '\0');
    if (H5Fget_file_image(id(), bytes.data(), bytes.size()) != n) fail("cannot take the image of " + file());
    return bytes;
}

void File::flush() { check_status(H5Fflush(id(), H5F_SCOPE_GLOBAL), "cannot flush " + file()); }

// ---- explicit instantiations ----

#define VIBROSHEAR_H5_ELEMENT(T)                                                                             \
    template std::vector<T> Dataset::read<T>() const;                                                        \
    template Dataset Location::write<T>(const std::string&, std::span<const T>, const std::vector<hsize_t>&);
VIBROSHEAR_H5_ELEMENT(double)
VIBROSHEAR_H5_ELEMENT(std::int64_t)
VIBROSHEAR_H5_ELEMENT(std::uint64_t)
VIBROSHEAR_H5_ELEMENT(std::int32_t)
VIBROSHEAR_H5_ELEMENT(std::int8_t)
VIBROSHEAR_H5_ELEMENT(std::uint8_t)
#undef VIBROSHEAR_H5_ELEMENT

}  // namespace vibroshear::h5
