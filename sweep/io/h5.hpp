// Small RAII wrappers over the HDF5 C API. Every identifier is owned by a
// move-only Handle that closes it with the matching H5*close; every failure is a
// std::runtime_error naming the file and the object. HDF5's own error printing is
// switched off: its innermost message is appended to the exception instead.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <hdf5.h>

namespace vibroshear::h5 {

// Owner of one HDF5 identifier. A null closer borrows (predefined types).
class Handle {
public:
    using Closer = herr_t (*)(hid_t);
    Handle() noexcept = default;
    Handle(hid_t id, Closer closer) noexcept : id_(id), closer_(closer) {}
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)), closer_(other.closer_) {}
    Handle& operator=(Handle&& other) noexcept;
    ~Handle() { reset(); }

    hid_t get() const noexcept { return id_; }
    bool valid() const noexcept { return id_ >= 0; }
    void reset() noexcept;

private:
    hid_t id_ = H5I_INVALID_HID;
    Closer closer_ = nullptr;
};

// Throws std::runtime_error("<what>: <HDF5's innermost message>") and clears the stack.
[[noreturn]] void fail(const std::string& what);
// Returns id, or fails with `what` when it is negative.
hid_t check_id(hid_t id, const std::string& what);
// Fails with `what` when status is negative.
void check_status(herr_t status, const std::string& what);

// Switches off HDF5's automatic error printing for this thread (done by File).
void quiet_errors();

// Identifiers open in all files (H5Fget_obj_count over everything): for leak checks.
std::int64_t open_object_count();

// Dataset element types the wrappers read and write.
template <class T>
concept Element = std::is_same_v<T, double> || std::is_same_v<T, std::int64_t> ||
                  std::is_same_v<T, std::uint64_t> || std::is_same_v<T, std::int32_t> ||
                  std::is_same_v<T, std::int8_t> || std::is_same_v<T, std::uint8_t>;

class Dataspace {
public:
    static Dataspace scalar();
    static Dataspace simple(const std::vector<hsize_t>& dims);
    explicit Dataspace(Handle handle) : handle_(std::move(handle)) {}
    hid_t id() const { return handle_.get(); }
    std::vector<hsize_t> dims() const;
    hsize_t size() const;  // number of elements

private:
    Handle handle_;
};

// An HDF5 enumeration over int8 values, as a plain description.
struct EnumType {
    std::vector<std::pair<std::string, std::int64_t>> members;  // name, value
    std::string_view name_of(std::int64_t value) const;         // "" when not a member
};

// How string datasets are stored.
enum class StringLayout { variable, fixed };

class Datatype {
public:
    explicit Datatype(Handle handle) : handle_(std::move(handle)) {}
    static Datatype borrowed(hid_t predefined) { return Datatype(Handle(predefined, nullptr)); }
    static Datatype utf8_variable();
    static Datatype utf8_fixed(std::size_t width);
    static Datatype enumeration(const EnumType& type, hid_t base);  // base: an integer type
    hid_t id() const { return handle_.get(); }

private:
    Handle handle_;
};

// An open attribute.
class Attribute {
public:
    Attribute(Handle handle, std::string where) : handle_(std::move(handle)), where_(std::move(where)) {}
    hid_t id() const { return handle_.get(); }
    const std::string& where() const { return where_; }
    Dataspace space() const;
    template <class T> std::vector<T> read() const;  // numeric, converted to T
    std::string read_string() const;                 // scalar, variable or fixed

private:
    Handle handle_;
    std::string where_;
};

// Anything that has attributes: file (root group), group, dataset.
class Object {
public:
    hid_t id() const { return handle_.get(); }
    const std::string& file() const { return file_; }
    const std::string& path() const { return path_; }
    std::string where() const;  // "file.h5:/jobs/mu", for messages

    bool has_attribute(const std::string& name) const;
    std::vector<std::string> attribute_names() const;
    // Writers replace an attribute of the same name.
    void write_attribute(const std::string& name, double value);
    void write_attribute(const std::string& name, std::int64_t value);
    void write_attribute(const std::string& name, std::uint64_t value);
    void write_attribute(const std::string& name, std::string_view value);  // UTF-8, variable length
    void write_attribute(const std::string& name, const char* value) { write_attribute(name, std::string_view(value)); }
    void write_attribute(const std::string& name, std::span<const std::int8_t> values);
    void write_attribute(const std::string& name, std::span<const double> values);
    Attribute open_attribute(const std::string& name) const;
    // Scalar attributes; numeric ones converted by HDF5 (int64 -> double is fine).
    template <class T> T attribute(const std::string& name) const;
    std::string string_attribute(const std::string& name) const;

protected:
    Object(Handle handle, std::string file, std::string path)
        : handle_(std::move(handle)), file_(std::move(file)), path_(std::move(path)) {}
    std::string child_path(const std::string& name) const;

private:
    void write_attribute_raw(const std::string& name, const Datatype& type, const Dataspace& space,
                             const void* data);
    Handle handle_;
    std::string file_;
    std::string path_;
};

class Dataset : public Object {
public:
    Dataset(Handle handle, std::string file, std::string path) : Object(std::move(handle), std::move(file), std::move(path)) {}
    Dataspace space() const;
    std::vector<hsize_t> dims() const;
    H5T_class_t type_class() const;
    bool is_unsigned() const;  // for integer types
    bool is_variable_string() const;

    template <class T> std::vector<T> read() const;  // numeric, row-major, converted to T
    std::vector<std::string> read_strings() const;   // 1-D, variable or fixed
    std::vector<std::int64_t> read_enum() const;     // enum dataset, values as integers
    EnumType enum_type() const;                      // its members

    // Dimension scales (hdf5_hl): this dataset becomes the scale named `name`,
    // or gets `scale` attached to its dimension `dim`.
    void make_scale(const std::string& name);
    void attach_scale(const Dataset& scale, unsigned dim);
    bool is_scale() const;
    bool is_attached(const Dataset& scale, unsigned dim) const;
};

class Group;

// Something that holds groups and datasets: a file or a group.
class Location : public Object {
public:
    Group create_group(const std::string& name);
    Group open_group(const std::string& name) const;
    Dataset open_dataset(const std::string& name) const;
    bool exists(const std::string& name) const;   // a direct child link of this name
    bool is_group(const std::string& name) const;
    bool is_dataset(const std::string& name) const;
    std::vector<std::string> members() const;      // in creation order when tracked, else by name

    // N-D row-major array of dims (product must equal data.size()).
    template <Element T>
    Dataset write(const std::string& name, std::span<const T> data, const std::vector<hsize_t>& dims);
    template <Element T>
    Dataset write(const std::string& name, std::span<const T> data) { return write<T>(name, data, {data.size()}); }
    Dataset write_strings(const std::string& name, const std::vector<std::string>& values,
                          StringLayout layout = StringLayout::variable);
    Dataset write_enum(const std::string& name, std::span<const std::int8_t> values, const EnumType& type);

protected:
    using Object::Object;

private:
    H5I_type_t child_type(const std::string& name) const;  // H5I_BADID when absent
    Dataset create_dataset(const std::string& name, const Datatype& type, const Dataspace& space);
};

class Group : public Location {
public:
    Group(Handle handle, std::string file, std::string path) : Location(std::move(handle), std::move(file), std::move(path)) {}
};

class File : public Location {
public:
    static File create(const std::filesystem::path& path);     // truncates
    static File open_read(const std::filesystem::path& path);  // read-only
    // A file held in memory only (HDF5's core driver, no backing store); `name` is for
    // messages. image() gives its bytes, a complete HDF5 file to write out as one piece.
    static File create_in_memory(const std::string& name);
    std::string image();
    void flush();

private:
    File(Handle handle, std::string file) : Location(std::move(handle), std::move(file), "/") {}
};

}  // namespace vibroshear::h5
