// A job's checkpoint: the engine state and the samples so far, written atomically and
// checksummed, and read back with its checks (see checkpoint.hpp).
#include "sweep/run/checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sweep/io/io_error.hpp"

namespace vibroshear {

namespace {

// 02: max_overlap after wall_time; 03: the lists' references and the energy account
// (SystemState); 04: the frictional state (tags, spins, torques, contact histories); 05: the
// diameters (size dispersity). A 04 checkpoint is read as one without dispersity.
constexpr char magic[8] = {'V', 'S', 'C', 'K', 'P', 'T', '0', '5'};
constexpr char magic_04[8] = {'V', 'S', 'C', 'K', 'P', 'T', '0', '4'};

std::uint64_t fnv1a(const char* data, std::size_t n) {
    std::uint64_t h = 0xcbf29ce484222325ULL;
    for (std::size_t i = 0; i < n; ++i) {
        h ^= static_cast<unsigned char>(data[i]);
        h *= 0x100000001b3ULL;
    }
    return h;
}

class Writer {
public:
    template <class T>
    void put(const T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
    }
    template <class T>
    void put(const std::vector<T>& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        put(static_cast<std::uint64_t>(v.size()));
        out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
    }
    std::string& bytes() { return out_; }

private:
    std::string out_;
};

class Reader {
public:
    Reader(const std::string& bytes, const std::filesystem::path& file) : in_(bytes), file_(file) {}
    template <class T>
    T get() {
        T v;
        need(sizeof(T));
        std::memcpy(&v, in_.data() + pos_, sizeof(T));
        pos_ += sizeof(T);
        return v;
    }
    template <class T>
    void get(std::vector<T>& v) {
        const auto n = get<std::uint64_t>();
        if (n > (in_.size() - pos_) / sizeof(T)) need(in_.size() + 1);  // truncated (and no overflow in n sizeof(T))
        v.resize(n);
        std::memcpy(v.data(), in_.data() + pos_, n * sizeof(T));
        pos_ += n * sizeof(T);
    }
    bool done() const { return pos_ == in_.size(); }

private:
    void need(std::size_t n) const {
        if (pos_ + n > in_.size()) throw std::runtime_error("checkpoint " + file_.string() + " is truncated");
    }
    const std::string& in_;
    std::filesystem::path file_;
    std::size_t pos_ = 0;
};

void put_series(Writer& w, const TimeSeries& s) {
    for (const SeriesField& f : series_fields) w.put(s.*f.member);
}
void get_series(Reader& r, TimeSeries& s) {
    for (const SeriesField& f : series_fields) r.get(s.*f.member);
}

// What a restored System needs to rebuild its lists as they were, and its energy account.
void put_lists_and_energy(Writer& w, const SystemState& s) {
    w.put(s.lists);
    for (const double v : {s.skin, s.top_wrap, s.bottom_z_ref, s.top_z_ref, s.top_x_ref, s.contact_margin, s.max_overlap})
        w.put(v);
    for (const auto* v : {&s.x_ref, &s.y_ref, &s.z_ref, &s.x_contact, &s.y_contact, &s.z_contact}) w.put(*v);
    w.put(s.contact_builds);
    w.put(s.energy_on);
    w.put(s.energy);
    // The frictional state (empty arrays without friction).
    w.put(s.tag);
    for (const auto* v : {&s.wx, &s.wy, &s.wz, &s.tx, &s.ty, &s.tz}) w.put(*v);
    w.put(s.history_key);
    for (const auto* v : {&s.history_x, &s.history_y, &s.history_z}) w.put(*v);
    w.put(s.diameter);  // (empty without size dispersity)
}
void get_lists_and_energy(Reader& r, SystemState& s, bool with_diameters) {
    s.lists = r.get<bool>();
    for (double* v : {&s.skin, &s.top_wrap, &s.bottom_z_ref, &s.top_z_ref, &s.top_x_ref, &s.contact_margin, &s.max_overlap})
        *v = r.get<double>();
    for (auto* v : {&s.x_ref, &s.y_ref, &s.z_ref, &s.x_contact, &s.y_contact, &s.z_contact}) r.get(*v);
    s.contact_builds = r.get<std::int64_t>();
    s.energy_on = r.get<bool>();
    s.energy = r.get<EnergyAccount>();
    r.get(s.tag);
    for (auto* v : {&s.wx, &s.wy, &s.wz, &s.tx, &s.ty, &s.tz}) r.get(*v);
    r.get(s.history_key);
    for (auto* v : {&s.history_x, &s.history_y, &s.history_z}) r.get(*v);
    if (with_diameters) r.get(s.diameter);
}


}  // namespace

void write_checkpoint(const std::filesystem::path& path, const JobCheckpoint& c) {
    Writer w;
    w.bytes().append(magic, sizeof(magic));
    w.put(c.job_id);
    w.put(c.step);
    w.put(c.wall_time);
    w.put(c.max_overlap);
    w.put(c.partial);
    put_series(w, c.series);
    const SystemState& s = c.state;
    w.put(s.step);
    for (const auto* v : {&s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz, &s.fx, &s.fy, &s.fz}) w.put(*v);
    w.put(s.top_z);
    w.put(s.top_vz);
    w.put(s.Fx_top);
    w.put(s.Fz_top);
    w.put(s.Fz_bottom);
    w.put(s.rebuilds);
    put_lists_and_energy(w, s);
    const std::uint64_t sum = fnv1a(w.bytes().data(), w.bytes().size());
    w.put(sum);
    write_file_atomically(path, w.bytes());
}

std::optional<JobCheckpoint> read_checkpoint(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return std::nullopt;
    std::ostringstream buffer;
    buffer << in.rdbuf();
    const std::string bytes = buffer.str();
    const bool v04 = bytes.size() >= sizeof(magic_04) && std::memcmp(bytes.data(), magic_04, sizeof(magic_04)) == 0;
    if (bytes.size() < sizeof(magic) + sizeof(std::uint64_t) ||
        (!v04 && std::memcmp(bytes.data(), magic, sizeof(magic)) != 0))
        throw std::runtime_error("checkpoint " + path.string() + " is not a vibroshear checkpoint");
    const std::size_t body = bytes.size() - sizeof(std::uint64_t);
    std::uint64_t stored;
    std::memcpy(&stored, bytes.data() + body, sizeof(stored));
    if (stored != fnv1a(bytes.data(), body))
        throw std::runtime_error("checkpoint " + path.string() + " is damaged (checksum mismatch)");
    const std::string payload = bytes.substr(sizeof(magic), body - sizeof(magic));
    Reader r(payload, path);
    JobCheckpoint c;
    c.job_id = r.get<std::uint64_t>();
    c.step = r.get<std::int64_t>();
    c.wall_time = r.get<double>();
    c.max_overlap = r.get<double>();
    c.partial = r.get<StepSums>();
    get_series(r, c.series);
    SystemState& s = c.state;
    s.step = r.get<std::int64_t>();
    for (auto* v : {&s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz, &s.fx, &s.fy, &s.fz}) r.get(*v);
    s.top_z = r.get<double>();
    s.top_vz = r.get<double>();
    s.Fx_top = r.get<double>();
    s.Fz_top = r.get<double>();
    s.Fz_bottom = r.get<double>();
    s.rebuilds = r.get<std::int64_t>();
    get_lists_and_energy(r, s, !v04);
    if (!r.done()) throw std::runtime_error("checkpoint " + path.string() + " has trailing bytes");
    return c;
}

}  // namespace vibroshear
