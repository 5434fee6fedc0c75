#include "ftsmc/hal/posix/file_slots.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>

namespace ftsmc::hal::posix::file_slots_detail {

namespace {
// Closes on every return path.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

bool regular_file(int fd) {
  struct stat st {};
  return ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode);
}
}  // namespace

bool read_erased_past_end(const std::string& path, size_t offset, uint8_t* dst, size_t n) {
  for (size_t i = 0; i < n; ++i) dst[i] = 0xFFu;
  Fd f{::open(path.c_str(), O_RDONLY | O_CLOEXEC)};
  if (f.fd < 0) return errno == ENOENT;  // no file yet: erased storage
  if (!regular_file(f.fd)) return false;
  size_t done = 0;
  while (done < n) {
    const ssize_t r = ::pread(f.fd, dst + done, n - done, static_cast<off_t>(offset + done));
    if (r < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (r == 0) break;  // end of file: the rest stays erased
    done += static_cast<size_t>(r);
  }
  return true;
}

bool write_synced(const std::string& path, size_t offset, const uint8_t* src, size_t n) {
  Fd f{::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644)};
  if (f.fd < 0 || !regular_file(f.fd)) return false;
  size_t done = 0;
  while (done < n) {
    const ssize_t w = ::pwrite(f.fd, src + done, n - done, static_cast<off_t>(offset + done));
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    done += static_cast<size_t>(w);
  }
  return ::fsync(f.fd) == 0;
}

}  // namespace ftsmc::hal::posix::file_slots_detail
