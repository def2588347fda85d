#include "core/util/atomic_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>

#include "core/util/error.hpp"

namespace graft {
namespace {

const std::string kTmp = ".tmp.";

std::filesystem::path temporary_beside(const std::filesystem::path& path) {
  static std::atomic<unsigned> counter{0};
  std::random_device rd;
  const std::string suffix =
      kTmp + std::to_string(::getpid()) + "." + std::to_string(counter++) + "." + std::to_string(rd() % 100000);
  return path.parent_path() / ("." + path.filename().string() + suffix);
}

// fsync so that the rename never exposes a file whose data is still only in the page cache.
void sync_file(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

void check_parent(const std::filesystem::path& path) {
  std::error_code ec;
  const auto parent = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  if (!std::filesystem::is_directory(parent, ec)) {
    throw InputError("cannot write " + path.string() + ": folder " + parent.string() + " does not exist");
  }
  if (std::filesystem::is_directory(path, ec)) {
    throw InputError("cannot write " + path.string() + ": it is a folder");
  }
}

// Writes a temporary beside `path`, flushed and synced; returns its name. Removes it on failure.
std::filesystem::path write_temporary(const std::filesystem::path& path,
                                      const std::function<void(std::ostream&)>& write, bool binary) {
  const auto tmp = temporary_beside(path);
  try {
    std::ofstream out(tmp, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
    if (!out) {
      throw InputError("cannot write " + path.string() + ": " + std::strerror(errno));
    }
    write(out);
    out.flush();
    if (!out) throw InputError("cannot write " + path.string() + ": write failed (disk full?)");
    out.close();
    sync_file(tmp);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
  return tmp;
}

}  // namespace

void remove_stale_temporaries(const std::filesystem::path& path) {
  const std::string prefix = "." + path.filename().string() + kTmp;
  const auto parent = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  std::error_code ec;
  for (std::filesystem::directory_iterator it(parent, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    // The writer's pid follows the prefix; a temporary of a live process is still being written.
    const long pid = std::strtol(name.c_str() + prefix.size(), nullptr, 10);
    if (pid <= 0) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    std::error_code rm;
    std::filesystem::remove(it->path(), rm);
  }
}

void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write,
                           bool binary) {
  write_files_atomically({{path, write, binary}});
}

void write_files_atomically(const std::vector<AtomicWrite>& files) {
  for (const auto& f : files) check_parent(f.path);
  for (const auto& f : files) remove_stale_temporaries(f.path);
  std::vector<std::filesystem::path> tmps;
  auto discard = [&] {
    std::error_code ec;
    for (const auto& t : tmps) std::filesystem::remove(t, ec);
  };
  try {
    for (const auto& f : files) tmps.push_back(write_temporary(f.path, f.write, f.binary));
  } catch (...) {
    discard();
    throw;
  }
  // With several files, the renames are the only moment a kill can part them, so they must be
  // quick: a rename over a file frees the old one's pages inside the call (tens of microseconds
  // for a large mesh). A second link to each old file, made beforehand and removed afterwards,
  // keeps that work out of the window.
  std::vector<std::filesystem::path> old_links;
  if (files.size() > 1) {
    for (const auto& f : files) {
      const auto link = temporary_beside(f.path);
      std::error_code ec;
      std::filesystem::create_hard_link(f.path, link, ec);
      if (!ec) old_links.push_back(link);
    }
  }
  auto drop_old_links = [&] {
    std::error_code ec;
    for (const auto& l : old_links) std::filesystem::remove(l, ec);
  };
  for (std::size_t k = 0; k < files.size(); ++k) {
    std::error_code ec;
    std::filesystem::rename(tmps[k], files[k].path, ec);
    if (ec) {
      // Files renamed before this one stay; the rest are discarded.
      tmps.erase(tmps.begin(), tmps.begin() + static_cast<long>(k));
      discard();
      drop_old_links();
      throw InputError("cannot write " + files[k].path.string() + ": " + ec.message());
    }
  }
  drop_old_links();
}

void write_text_atomically(const std::filesystem::path& path, const std::string& text) {
  write_file_atomically(path, [&](std::ostream& out) { out << text; });
}

}  // namespace graft
