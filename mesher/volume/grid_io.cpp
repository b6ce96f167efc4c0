#include "mesher/volume/grid_io.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iomanip>
#include <limits>
#include <sstream>

#include "mesher/core/atomic_file.hpp"
#include "mesher/core/error.hpp"
#include "mesher/core/text_file.hpp"

namespace molmesh {

// ---------------------------------------------------------------------------------------------
// OpenDX

void write_dx(const std::string& path, const ScalarGrid& grid, const std::string& comment) {
  const GridSpec& g = grid.spec;
  write_file_atomically(path, [&](std::ostream& out) {
    out << "# molmesh volume";
    if (!comment.empty()) out << ": " << comment;
    out << "\n";
    out << std::setprecision(std::numeric_limits<double>::max_digits10);
    out << "object 1 class gridpositions counts " << g.counts[0] << ' ' << g.counts[1] << ' '
        << g.counts[2] << "\n";
    out << "origin " << g.origin.x() << ' ' << g.origin.y() << ' ' << g.origin.z() << "\n";
    out << "delta " << g.spacing << " 0 0\n";
    out << "delta 0 " << g.spacing << " 0\n";
    out << "delta 0 0 " << g.spacing << "\n";
    out << "object 2 class gridconnections counts " << g.counts[0] << ' ' << g.counts[1] << ' '
        << g.counts[2] << "\n";
    out << "object 3 class array type double rank 0 items " << g.size() << " data follows\n";
    // Values are written with z fastest, as stored; APBS puts three on a line.
    char buffer[32];
    for (std::size_t n = 0; n < grid.values.size(); ++n) {
      // Shortest text that reads back to the same double.
      const auto result = std::to_chars(buffer, buffer + sizeof buffer, grid.values[n]);
      out.write(buffer, result.ptr - buffer);
      out.put((n % 3 == 2 || n + 1 == grid.values.size()) ? '\n' : ' ');
    }
    out << "attribute \"dep\" string \"positions\"\n";
    out << "object \"regular positions regular connections\" class field\n";
    out << "component \"positions\" value 1\n";
    out << "component \"connections\" value 2\n";
    out << "component \"data\" value 3\n";
  });
}

namespace {

// Splits text into whitespace-separated tokens, remembering each token's line.
class TokenStream {
 public:
  TokenStream(const std::string& text, std::string source) : text_(text), source_(std::move(source)) {}

  // Next token, skipping '#' comments; empty at the end of the text.
  std::string_view next() {
    for (;;) {
      while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) {
        if (text_[pos_] == '\n') ++line_;
        ++pos_;
      }
      if (pos_ < text_.size() && text_[pos_] == '#') {
        while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
        continue;
      }
      break;
    }
    const std::size_t begin = pos_;
    while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    return std::string_view(text_).substr(begin, pos_ - begin);
  }

  void expect(std::string_view word) {
    const auto token = next();
    if (token != word) fail("expected '" + std::string(word) + "', found '" + std::string(token) + "'");
  }

  double number(const char* what) {
    const auto token = next();
    double value = 0.0;
    const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
    if (token.empty() || result.ec != std::errc() || result.ptr != token.data() + token.size())
      fail(std::string(what) + " '" + std::string(token) + "' is not a number");
    if (!std::isfinite(value)) fail(std::string(what) + " is " + std::string(token) + ", not a finite number");
    return value;
  }

  std::size_t count(const char* what) {
    const double value = number(what);
    if (value < 1.0 || value != std::floor(value) || value > 1e9)
      fail(std::string(what) + " must be a positive whole number");
    return static_cast<std::size_t>(value);
  }

  [[noreturn]] void fail(const std::string& problem) const { throw line_error(source_, line_, problem); }

  std::size_t bytes_left() const { return text_.size() - pos_; }

 private:
  const std::string& text_;
  std::string source_;
  std::size_t pos_ = 0;
  long line_ = 1;
};

}  // namespace

ScalarGrid read_dx(const std::string& path) {
  const std::string text = read_text_file(path);
  TokenStream tokens(text, path);
  ScalarGrid grid;
  GridSpec& g = grid.spec;

  for (const char* word : {"object", "1", "class", "gridpositions", "counts"}) tokens.expect(word);
  double total = 1.0;
  for (auto& c : g.counts) total *= double(c = tokens.count("grid count"));
  if (total > double(std::size_t(1) << 32))
    tokens.fail("the grid has " + std::to_string(total) + " samples, more than molmesh reads (2^32)");
  tokens.expect("origin");
  for (int a = 0; a < 3; ++a) g.origin[a] = tokens.number("origin coordinate");
  Eigen::Matrix3d delta;
  for (int row = 0; row < 3; ++row) {
    tokens.expect("delta");
    for (int a = 0; a < 3; ++a) delta(row, a) = tokens.number("delta component");
  }
  const double h = delta(0, 0);
  if (!(h > 0.0) || delta(1, 1) != h || delta(2, 2) != h ||
      (delta - h * Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() != 0.0)
    tokens.fail("only axis-aligned grids with equal positive spacing are supported "
                "(APBS writes these); resample the map first");
  g.spacing = h;

  for (const char* word : {"object", "2", "class", "gridconnections", "counts"}) tokens.expect(word);
  for (auto c : g.counts)
    if (tokens.count("grid count") != c) tokens.fail("gridconnections counts differ from gridpositions counts");
  for (const char* word : {"object", "3", "class", "array", "type"}) tokens.expect(word);
  const auto type = tokens.next();
  if (type != "double" && type != "float") tokens.fail("array type must be double or float, found '" + std::string(type) + "'");
  tokens.expect("rank");
  tokens.expect("0");
  tokens.expect("items");
  if (tokens.count("item count") != g.size())
    tokens.fail("item count differs from the product of the grid counts");
  tokens.expect("data");
  tokens.expect("follows");

  // Every value takes at least a digit and a separator. A header announcing more values than
  // the rest of the file can hold is caught here, before memory is reserved for them.
  const std::size_t room = tokens.bytes_left() / 2 + 1;
  if (g.size() > room)
    tokens.fail("the header announces " + std::to_string(g.size()) + " grid values but the rest of "
                "the file has room for at most " + std::to_string(room) +
                "; the file is truncated or its counts are wrong (write it again with APBS or molmesh volume)");
  grid.values.resize(g.size());
  for (auto& v : grid.values) v = tokens.number("grid value");
  // What follows is attribute/field boilerplate; a further number means too many values.
  const auto trailer = tokens.next();
  if (!trailer.empty() && (std::isdigit(static_cast<unsigned char>(trailer[0])) || trailer[0] == '-' || trailer[0] == '.'))
    tokens.fail("more grid values than the header's item count");
  return grid;
}

// ---------------------------------------------------------------------------------------------
// VTK image data

namespace {

void append_base64(std::string& out, const unsigned char* data, std::size_t size) {
  static const char alphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::size_t n = 0;
  for (; n + 2 < size; n += 3) {
    const std::uint32_t v = (std::uint32_t(data[n]) << 16) | (std::uint32_t(data[n + 1]) << 8) | data[n + 2];
    out += alphabet[(v >> 18) & 63];
    out += alphabet[(v >> 12) & 63];
    out += alphabet[(v >> 6) & 63];
    out += alphabet[v & 63];
  }
  if (n < size) {
    std::uint32_t v = std::uint32_t(data[n]) << 16;
    if (n + 1 < size) v |= std::uint32_t(data[n + 1]) << 8;
    out += alphabet[(v >> 18) & 63];
    out += alphabet[(v >> 12) & 63];
    out += n + 1 < size ? alphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
}

// VTK's binary inline format: base64 of (byte count as UInt64, then the bytes).
std::string vtk_binary_block(const ScalarGrid& field) {
  const GridSpec& g = field.spec;
  std::vector<unsigned char> bytes(sizeof(std::uint64_t) + g.size() * sizeof(double));
  const std::uint64_t payload = g.size() * sizeof(double);
  std::memcpy(bytes.data(), &payload, sizeof payload);
  unsigned char* out = bytes.data() + sizeof payload;
  // VTK wants x fastest; the grid stores z fastest.
  for (std::size_t k = 0; k < g.counts[2]; ++k)
    for (std::size_t j = 0; j < g.counts[1]; ++j)
      for (std::size_t i = 0; i < g.counts[0]; ++i, out += sizeof(double))
        std::memcpy(out, &field.values[g.index(i, j, k)], sizeof(double));
  std::string encoded;
  encoded.reserve(bytes.size() * 4 / 3 + 4);
  append_base64(encoded, bytes.data(), bytes.size());
  return encoded;
}

}  // namespace

void write_vti(const std::string& path, const std::vector<std::string>& names,
               const std::vector<const ScalarGrid*>& fields) {
  if (fields.empty() || names.size() != fields.size())
    throw InputError("write_vti: one name per field is required");
  const GridSpec& g = fields.front()->spec;
  for (const auto* field : fields)
    if (field->spec.counts != g.counts || field->values.size() != g.size())
      throw InputError("write_vti: all fields must share one grid");

  write_file_atomically(path, [&](std::ostream& out) {
    out << std::setprecision(std::numeric_limits<double>::max_digits10);
    out << "<?xml version=\"1.0\"?>\n"
        << "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" "
           "header_type=\"UInt64\">\n";
    const std::string extent = "0 " + std::to_string(g.counts[0] - 1) + " 0 " +
                               std::to_string(g.counts[1] - 1) + " 0 " +
                               std::to_string(g.counts[2] - 1);
    out << "  <ImageData WholeExtent=\"" << extent << "\" Origin=\"" << g.origin.x() << ' '
        << g.origin.y() << ' ' << g.origin.z() << "\" Spacing=\"" << g.spacing << ' ' << g.spacing
        << ' ' << g.spacing << "\">\n";
    out << "    <Piece Extent=\"" << extent << "\">\n";
    out << "      <PointData Scalars=\"" << names.front() << "\">\n";
    for (std::size_t f = 0; f < fields.size(); ++f) {
      out << "        <DataArray type=\"Float64\" Name=\"" << names[f]
          << "\" NumberOfComponents=\"1\" format=\"binary\">\n          "
          << vtk_binary_block(*fields[f]) << "\n        </DataArray>\n";
    }
    out << "      </PointData>\n      <CellData/>\n    </Piece>\n  </ImageData>\n</VTKFile>\n";
  });
}

}  // namespace molmesh
