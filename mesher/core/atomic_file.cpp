#include "mesher/core/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <utility>

#include "mesher/core/error.hpp"

namespace molmesh {

namespace {

// So that a rename never publishes a file whose data the kernel has not yet written.
bool flush_to_disk(const std::string& path) {
  const int descriptor = ::open(path.c_str(), O_RDONLY);
  if (descriptor < 0) return false;
  const bool synced = ::fsync(descriptor) == 0;
  return ::close(descriptor) == 0 && synced;
}

}  // namespace

void write_file_atomically(const std::string& path,
                           const std::function<void(std::ostream&)>& write) {
  const std::string temporary = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out)
      throw InputError("cannot create output file " + path + ": " + std::strerror(errno) +
                       " (check that the directory exists and is writable)");
    try {
      write(out);
    } catch (...) {
      out.close();
      std::remove(temporary.c_str());
      throw;
    }
    out.close();
    if (out.fail() || !flush_to_disk(temporary)) {
      std::remove(temporary.c_str());
      throw InputError("failed writing output file " + path + " (disk full?)");
    }
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(temporary.c_str());
    throw InputError("cannot move finished output into place at " + path + ": " + reason);
  }
}

StagedFile::StagedFile(std::string path)
    : path_(std::move(path)), temporary_(path_ + ".staged." + std::to_string(::getpid())) {}

StagedFile::~StagedFile() {
  if (!committed_) std::remove(temporary_.c_str());
}

void StagedFile::write(const std::function<void(const std::string& temporary)>& write) const {
  try {
    write(temporary_);
  } catch (const InputError& error) {
    std::string message = error.what();
    for (std::size_t at = message.find(temporary_); at != std::string::npos; at = message.find(temporary_, at + path_.size()))
      message.replace(at, temporary_.size(), path_);
    throw InputError(message);
  }
}

void StagedFile::commit() {
  if (std::rename(temporary_.c_str(), path_.c_str()) != 0)
    throw InputError("cannot move finished output into place at " + path_ + ": " + std::strerror(errno));
  committed_ = true;
}

}  // namespace molmesh
