#include "core/util/read_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/util/error.hpp"

namespace graft {
namespace {

std::string kind_problem(const std::filesystem::path& path, mode_t mode) {
  if (S_ISDIR(mode)) return path.string() + ": is a folder, not a file";
  if (!S_ISREG(mode)) return path.string() + ": not a regular file (a FIFO, device or socket)";
  return "";
}

std::string errno_problem(const std::filesystem::path& path, int err) {
  if (err == ENOENT) return path.string() + ": no such file";
  if (err == ELOOP) return path.string() + ": cannot read (a loop of symbolic links)";
  return path.string() + ": cannot read (" + std::strerror(err) + ")";
}

}  // namespace

std::string why_not_a_regular_file(const std::filesystem::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return errno_problem(path, errno);
  return kind_problem(path, st.st_mode);
}

std::string read_regular_file(const std::filesystem::path& path) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer; fstat then refuses it. Checking the
  // opened descriptor (not the path beforehand) leaves no window for the path to change.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    if (err == EISDIR) throw InputError(path.string() + ": is a folder, not a file");
    throw InputError(errno_problem(path, err));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw InputError(errno_problem(path, errno));
  if (const std::string problem = kind_problem(path, st.st_mode); !problem.empty()) throw InputError(problem);
  std::string data;
  if (st.st_size > 0) data.reserve(static_cast<std::size_t>(st.st_size));
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError(errno_problem(path, errno));
    }
    if (n == 0) break;
    data.append(buf, static_cast<std::size_t>(n));
  }
  return data;
}

}  // namespace graft
