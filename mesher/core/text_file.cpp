#include "mesher/core/text_file.hpp"

#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <memory>

#include "mesher/core/error.hpp"

namespace molmesh {

std::string read_text_file(const std::string& path) {
  std::string text = read_file_bytes(path);
  normalize_line_endings(text);
  return text;
}

std::string read_file_bytes(const std::string& path) {
  // gzopen reads uncompressed files transparently, so one path serves both.
  errno = 0;
  gzFile file = gzopen(path.c_str(), "rb");
  if (!file)
    throw InputError("cannot open " + path + ": " + std::strerror(errno ? errno : ENOENT));
  std::unique_ptr<gzFile_s, int (*)(gzFile)> closer(file, gzclose);
  gzbuffer(file, 1 << 16);

  std::string text;
  char buffer[1 << 16];
  for (;;) {
    const int got = gzread(file, buffer, sizeof buffer);
    if (got < 0) {
      int code = 0;
      const char* message = gzerror(file, &code);
      throw InputError("cannot read " + path + ": " + (message ? message : "read error") +
                       " (is it a truncated or corrupt .gz file?)");
    }
    if (got == 0) break;
    text.append(buffer, std::size_t(got));
  }
  // zlib reports a gzip stream that stops early only as a soft error: reads end as at end of file.
  int code = 0;
  gzerror(file, &code);
  if (code == Z_BUF_ERROR)
    throw InputError("cannot read " + path + ": the compressed data ends early (truncated file?)");
  return text;
}

void normalize_line_endings(std::string& text) {
  if (text.find('\r') == std::string::npos) return;
  std::size_t out = 0;
  for (std::size_t in = 0; in < text.size(); ++in) {
    if (text[in] == '\r') {
      text[out++] = '\n';
      if (in + 1 < text.size() && text[in + 1] == '\n') ++in;
    } else {
      text[out++] = text[in];
    }
  }
  text.resize(out);
}

}  // namespace molmesh
