// I/O errors and atomic writes (see io_error.hpp).
#include "sweep/io/io_error.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>

namespace vibroshear {

void throw_io_error(const std::string& what, const std::filesystem::path& path, int err) {
    throw IoError(what + " " + path.string() + ": " + std::strerror(err));
}

void injected_io_fault(const std::filesystem::path& path) {
    static const std::pair<std::string, int> fault = [] {
        const char* v = std::getenv("VIBROSHEAR_TEST_IO_FAULT");
        if (v == nullptr || *v == '\0') return std::pair<std::string, int>{};
        std::string text = v;
        int err = ENOSPC;
        if (const auto colon = text.rfind(':'); colon != std::string::npos) {
            const std::string name = text.substr(colon + 1);
            text.resize(colon);
            err = name == "EACCES" ? EACCES : name == "EIO" ? EIO : name == "EROFS" ? EROFS : ENOSPC;
        }
        return std::pair{text, err};
    }();
    if (!fault.first.empty() && path.string().find(fault.first) != std::string::npos)
        throw_io_error("cannot write", path, fault.second);
}

void write_atomically(const std::filesystem::path& path,
                      const std::function<void(const std::filesystem::path& tmp)>& write) {
    const std::filesystem::path tmp = path.string() + ".tmp";
    const auto discard = [&tmp] { ::unlink(tmp.c_str()); };
    try {
        injected_io_fault(tmp);
        write(tmp);
    } catch (const IoError&) {
        discard();
        throw;
    } catch (const std::exception& e) {
        discard();
        throw IoError("cannot write " + tmp.string() + ": " + e.what());
    }
    const int fd = ::open(tmp.c_str(), O_RDONLY);
    if (fd < 0 || ::fsync(fd) != 0) {
        const int err = errno;
        if (fd >= 0) ::close(fd);
        discard();
        throw_io_error("cannot sync", tmp, err);
    }
    ::close(fd);
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        const int err = errno;
        discard();
        throw_io_error("cannot rename " + tmp.string() + " into", path, err);
    }
    // Make the rename itself durable.
    const int dir = ::open(path.parent_path().empty() ? "." : path.parent_path().c_str(), O_RDONLY);
    if (dir >= 0) {
        ::fsync(dir);
        ::close(dir);
    }
}

void write_file_atomically(const std::filesystem::path& path, const std::string& bytes) {
    write_atomically(path, [&bytes](const std::filesystem::path& tmp) {
        const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd < 0) throw_io_error("cannot create", tmp, errno);
        std::size_t done = 0;
        while (done < bytes.size()) {
            const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
            if (n < 0) {
                if (errno == EINTR) continue;
                const int err = errno;
                ::close(fd);
                throw_io_error("cannot write", tmp, err);
            }
            done += static_cast<std::size_t>(n);
        }
        if (::close(fd) != 0) throw_io_error("cannot write", tmp, errno);
    });
}

}  // namespace vibroshear
