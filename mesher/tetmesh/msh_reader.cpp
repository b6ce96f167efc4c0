#include "mesher/tetmesh/msh_reader.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>
#include <utility>

#include "mesher/core/error.hpp"
#include "mesher/core/text_file.hpp"

namespace molmesh {

namespace {

constexpr const char* convert_hint =
    "save the mesh as MSH 4.1, e.g. gmsh FILE -save -format msh41 -o NEW.msh";

// Meshes are in Å; anything farther out is a corrupt file, and would overflow the volumes the
// solver computes from the coordinates.
constexpr double max_coordinate_magnitude = 1e6;

// Whitespace-separated tokens, each with the line it is on; in the data of a binary file's
// $Entities, $Nodes and $Elements, raw numbers instead, each with its byte offset.
class MshTokens {
 public:
  MshTokens(const std::string& text, std::string path) : text_(text), path_(std::move(path)) {}

  // The next token; empty at the end of the text.
  std::string_view next() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    token_line_ = line_;
    const std::size_t begin = pos_;
    value_offset_ = begin;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return std::string_view(text_).substr(begin, pos_ - begin);
  }

  // What is left of the current line, without surrounding blanks: names may hold spaces.
  std::string_view rest_of_line() {
    const std::size_t end = std::min(text_.find('\n', pos_), text_.size());
    std::string_view rest = std::string_view(text_).substr(pos_, end - pos_);
    pos_ = end;
    while (!rest.empty() && is_space(rest.front())) rest.remove_prefix(1);
    while (!rest.empty() && is_space(rest.back())) rest.remove_suffix(1);
    return rest;
  }

  [[noreturn]] void fail(const std::string& problem) const {
    if (binary_) throw InputError(path_ + ": byte " + std::to_string(value_offset_) + ": " + problem);
    throw line_error(path_, token_line_, problem);
  }

  void expect(std::string_view word, const std::string& context) {
    const std::string_view token = next();
    if (token != word)
      fail("expected " + std::string(word) + " " + context + ", found " + shown(token) +
           " (is the file truncated, or do the counts in a section header not match its content?)");
  }

  // Binary MSH stores the numbers the text would hold as the C types of the writer's machine:
  // ints for dimensions, entity tags, types and flags, size_t for counts and node and element
  // tags, doubles for coordinates. So integer<int>, count and real read 4, 8 and 8 bytes there.
  // start_binary_data comes after the section's header line, whose newline it passes.
  void start_binary_data() {
    if (pos_ < text_.size() && text_[pos_] == '\n') {
      ++pos_;
      ++line_;
    }
    binary_ = true;
  }
  void end_binary_data() { binary_ = false; }

  template <typename Integer>
  Integer integer(const std::string& what, Integer min, Integer max) {
    if (binary_) {
      const Integer value = raw<Integer>(what);
      if (value < min || value > max)
        fail(what + " " + std::to_string(value) + " is not a whole number from " + std::to_string(min) + " to " +
             std::to_string(max));
      return value;
    }
    const std::string_view token = next_value(what);
    Integer value{};
    const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (token.empty() || error != std::errc() || end != token.data() + token.size() ||
        value < min || value > max)
      fail(what + " " + shown(token) + " is not a whole number from " + std::to_string(min) +
           " to " + std::to_string(max));
    return value;
  }

  std::size_t count(const std::string& what) {
    return integer<std::size_t>(what, 0, std::numeric_limits<std::size_t>::max());
  }

  double real(const std::string& what) {
    if (binary_) {
      const double value = raw<double>(what);
      if (!std::isfinite(value)) fail(what + " " + std::to_string(value) + " is not finite");
      return value;
    }
    const std::string_view token = next_value(what);
    double value = 0.0;
    const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (token.empty() || error != std::errc() || end != token.data() + token.size())
      fail(what + " " + shown(token) + " is not a number");
    if (!std::isfinite(value)) fail(what + " " + shown(token) + " is not finite");
    return value;
  }

 private:
  std::string_view next_value(const std::string& what) {
    const std::string_view token = next();
    if (token.empty()) fail("the file ends where the " + what + " should be; is the file truncated?");
    return token;
  }

  template <typename Number>
  Number raw(const std::string& what) {
    value_offset_ = pos_;
    if (text_.size() - pos_ < sizeof(Number))
      fail("the file ends where the " + what + " should be; is the file truncated?");
    Number value;
    std::memcpy(&value, text_.data() + pos_, sizeof(Number));
    pos_ += sizeof(Number);
    return value;
  }

  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

  static std::string shown(std::string_view token) {
    if (token.empty()) return "the end of the file";
    constexpr std::size_t longest = 40;
    return "'" + std::string(token.substr(0, longest)) + (token.size() > longest ? "...'" : "'");
  }

  const std::string& text_;
  std::string path_;
  std::size_t pos_ = 0;
  long line_ = 1;
  long token_line_ = 1;
  bool binary_ = false;
  std::size_t value_offset_ = 0;  // of the last token or raw number read
};

struct ElementType {
  int dimension;
  std::size_t nodes;
};

// Gmsh's element types up to third order (gmsh.info, "MSH file format"), by type number.
std::optional<ElementType> element_type(int type) {
  static const std::map<int, ElementType> types = {
      {1, {1, 2}},   {2, {2, 3}},   {3, {2, 4}},   {4, {3, 4}},   {5, {3, 8}},   {6, {3, 6}},
      {7, {3, 5}},   {8, {1, 3}},   {9, {2, 6}},   {10, {2, 9}},  {11, {3, 10}}, {12, {3, 27}},
      {13, {3, 18}}, {14, {3, 14}}, {15, {0, 1}},  {16, {2, 8}},  {17, {3, 20}}, {18, {3, 15}},
      {19, {3, 13}}, {20, {2, 9}},  {21, {2, 10}}, {22, {2, 12}}, {23, {2, 15}}, {24, {2, 15}},
      {25, {2, 21}}, {26, {1, 4}},  {27, {1, 5}},  {28, {1, 6}},  {29, {3, 20}}, {30, {3, 35}},
      {31, {3, 56}}};
  const auto found = types.find(type);
  if (found == types.end()) return std::nullopt;
  return found->second;
}

constexpr int gmsh_triangle = 2, gmsh_triangle6 = 9, gmsh_tetrahedron = 4, gmsh_tetrahedron10 = 11;

class MshParser {
 public:
  MshParser(const std::string& text, const std::string& path) : text_(text), path_(path), tokens_(text, path) {}

  MshMesh parse() {
    read_format();
    require_complete_last_section();
    for (std::string_view section = tokens_.next(); !section.empty(); section = tokens_.next())
      read_section(section);
    return std::move(mesh_);
  }

 private:
  // Every section ends in an $End line, so a file whose last line is not one was cut short. Said
  // up front, since a file cut inside a number would otherwise be read as a shorter number.
  void require_complete_last_section() const {
    const std::size_t end = text_.find_last_not_of(" \t\r\n\f\v");
    if (end == std::string::npos) return;
    const std::size_t newline = text_.find_last_of('\n', end);
    const std::size_t begin = newline == std::string::npos ? 0 : newline + 1;
    if (text_.compare(begin, 4, "$End") == 0) return;
    const long line = 1 + long(std::count(text_.begin(), text_.begin() + long(begin), '\n'));
    throw line_error(path_, line, "the file ends inside a section (its last line is not an $End line); is the file "
                                  "truncated?");
  }

  void read_format() {
    if (tokens_.next() != "$MeshFormat")
      tokens_.fail("not a Gmsh mesh: the file must begin with $MeshFormat (molmesh reads Gmsh MSH "
                   "4.1, as molmesh mesh writes it)");
    const std::string_view version = tokens_.next();
    if (version != "4.1")
      tokens_.fail("MSH version '" + std::string(version.substr(0, 20)) + "' is not supported; " +
                   convert_hint);
    binary_ = tokens_.integer<int>("file type", 0, 1) == 1;
    const int data_size = tokens_.integer<int>("data size", 1, 16);
    if (binary_) {
      if (data_size != int(sizeof(std::size_t)))
        tokens_.fail("a binary mesh with " + std::to_string(data_size) + "-byte counts; molmesh reads " +
                     std::to_string(sizeof(std::size_t)) + "-byte ones; " + convert_hint);
      // The writer's 1, which reads as 1 only in the same byte order.
      tokens_.start_binary_data();
      if (tokens_.integer<int>("byte-order check", std::numeric_limits<int>::min(), std::numeric_limits<int>::max()) != 1)
        tokens_.fail("a binary mesh written in the other byte order; " + std::string(convert_hint));
      tokens_.end_binary_data();
    }
    tokens_.expect("$EndMeshFormat", "after the version line");
    seen_.insert("$MeshFormat");
  }

  void read_section(std::string_view section) {
    if (section.front() != '$')
      tokens_.fail("expected a section header such as $Nodes, found '" +
                   std::string(section.substr(0, 40)) + "'");
    const std::string name(section);
    if (!seen_.insert(name).second) tokens_.fail("a second " + name + " section; a mesh has one");
    if (name == "$PhysicalNames") return read_physical_names();  // text in binary files too
    if (name == "$Entities") return in_file_encoding([this] { read_entities(); });
    if (name == "$Nodes") return in_file_encoding([this] { read_nodes(); });
    if (name == "$Elements") return in_file_encoding([this] { read_elements(); });
    if (name == "$PartitionedEntities")
      tokens_.fail("partitioned meshes are not supported; save the mesh without partitions");
    skip_section(name);
  }

  // Reads a section whose numbers a binary file holds as raw bytes; its $End line is text.
  template <class ReadSection>
  void in_file_encoding(ReadSection read_section) {
    if (binary_) tokens_.start_binary_data();
    read_section();
    tokens_.end_binary_data();
  }

  // Sections molmesh has no use for ($Periodic, $NodeData, $Comments, ...) end with $End<name>.
  void skip_section(const std::string& name) {
    const std::string end = "$End" + name.substr(1);
    for (std::string_view token = tokens_.next(); token != end; token = tokens_.next())
      if (token.empty()) tokens_.fail("section " + name + " has no " + end + " (truncated file?)");
  }

  void read_physical_names() {
    const std::size_t names = tokens_.count("number of physical names");
    for (std::size_t n = 0; n < names; ++n) {
      tokens_.integer<int>("physical group dimension", 0, 3);
      physical_tag();
      const std::string_view name = tokens_.rest_of_line();
      if (name.size() < 2 || name.front() != '"' || name.back() != '"')
        tokens_.fail("a physical name must be one quoted string, e.g. \"solvent\"");
    }
    tokens_.expect("$EndPhysicalNames", "after " + std::to_string(names) + " physical names");
  }

  int physical_tag() { return tokens_.integer<int>("physical tag", 1, std::numeric_limits<int>::max()); }
  int entity_tag() { return tokens_.integer<int>("entity tag", 1, std::numeric_limits<int>::max()); }

  void read_entities() {
    if (seen_.count("$Nodes") || seen_.count("$Elements"))
      tokens_.fail("$Entities must come before $Nodes and $Elements, as Gmsh writes them");
    std::array<std::size_t, 4> counts{};
    for (std::size_t& count : counts) count = tokens_.count("number of entities");
    for (int dimension = 0; dimension < 4; ++dimension)
      for (std::size_t n = 0; n < counts[std::size_t(dimension)]; ++n) read_entity(dimension);
    tokens_.expect("$EndEntities", "after the entities the section header counts");
  }

  // Points: tag x y z physicals; curves, surfaces and volumes: tag box(6) physicals bounding.
  void read_entity(int dimension) {
    const int tag = entity_tag();
    for (int c = 0; c < (dimension == 0 ? 3 : 6); ++c) tokens_.real("entity coordinate");
    // Grown tag by tag: a count in the file is not trusted with an allocation.
    std::vector<int> physicals;
    const std::size_t physical_count = tokens_.count("number of physical tags");
    for (std::size_t p = 0; p < physical_count; ++p) physicals.push_back(physical_tag());
    if (dimension > 0) {
      const std::size_t bounding = tokens_.count("number of bounding entities");
      for (std::size_t b = 0; b < bounding; ++b)
        if (tokens_.integer<int>("bounding entity tag", -std::numeric_limits<int>::max(),
                                 std::numeric_limits<int>::max()) == 0)
          tokens_.fail("bounding entity tag 0; entity tags start at 1");
    }
    if (entity_index_.count({dimension, tag}))
      tokens_.fail("entity " + std::to_string(tag) + " of dimension " + std::to_string(dimension) +
                   " is defined twice");
    entity_index_[{dimension, tag}] = mesh_.physical_tags_of_entity.size();
    mesh_.physical_tags_of_entity.push_back(std::move(physicals));
  }

  // The entity an element block lies on; one Gmsh would create on the fly has no physical tags.
  std::size_t entity_of_block(int dimension, int tag) {
    const auto [it, inserted] = entity_index_.emplace(std::make_pair(dimension, tag), mesh_.physical_tags_of_entity.size());
    if (inserted) mesh_.physical_tags_of_entity.emplace_back();
    return it->second;
  }

  struct TagRange {
    std::size_t min = 0, max = 0;
  };

  // "numEntityBlocks numItems minTag maxTag", as $Nodes and $Elements begin.
  std::pair<std::size_t, std::size_t> section_header(const char* items, TagRange& range) {
    const std::size_t blocks = tokens_.count("number of entity blocks");
    const std::size_t total = tokens_.count(std::string("number of ") + items);
    range.min = tokens_.count(std::string("smallest ") + items + " tag");
    range.max = tokens_.count(std::string("largest ") + items + " tag");
    if (total > 0 && (range.min == 0 || range.min > range.max))
      tokens_.fail(std::string(items) + " tags run from " + std::to_string(range.min) + " to " +
                   std::to_string(range.max) + "; tags start at 1 and the largest comes second");
    return {blocks, total};
  }

  std::size_t tag_in(const TagRange& range, const char* what) {
    return tokens_.integer<std::size_t>(what, std::max<std::size_t>(range.min, 1), range.max);
  }

  void read_nodes() {
    TagRange range;
    const auto [blocks, total] = section_header("node", range);
    std::size_t read = 0;
    for (std::size_t b = 0; b < blocks; ++b) read += read_node_block(range);
    if (read != total)
      tokens_.fail("the $Nodes header announces " + std::to_string(total) + " nodes, its blocks hold " +
                   std::to_string(read));
    tokens_.expect("$EndNodes", "after the nodes the section header counts");
  }

  // "entityDim entityTag parametric count", the node tags, then their coordinates.
  std::size_t read_node_block(const TagRange& range) {
    const int dimension = tokens_.integer<int>("entity dimension", 0, 3);
    entity_tag();
    const bool parametric = tokens_.integer<int>("parametric flag", 0, 1) == 1;
    const std::size_t count = tokens_.count("number of nodes in the block");
    std::vector<std::size_t> tags;
    for (std::size_t n = 0; n < count; ++n) {
      tags.push_back(tag_in(range, "node tag"));
      if (mesh_.nodes.count(tags.back()))
        tokens_.fail("node " + std::to_string(tags.back()) + " is defined twice");
      mesh_.nodes[tags.back()] = {};
    }
    for (const std::size_t tag : tags) {
      std::array<double, 3>& position = mesh_.nodes[tag];
      for (double& x : position) {
        x = tokens_.real("node coordinate");
        if (std::abs(x) > max_coordinate_magnitude)
          tokens_.fail("node " + std::to_string(tag) + " lies more than 1e6 from the origin; "
                       "coordinates are in Å (is the file corrupt?)");
      }
      for (int u = 0; u < (parametric ? dimension : 0); ++u) tokens_.real("parametric coordinate");
    }
    return count;
  }

  void read_elements() {
    if (!seen_.count("$Nodes")) tokens_.fail("$Elements comes before $Nodes; the nodes must come first");
    TagRange range;
    const auto [blocks, total] = section_header("element", range);
    std::size_t read = 0;
    for (std::size_t b = 0; b < blocks; ++b) read += read_element_block(range);
    if (read != total)
      tokens_.fail("the $Elements header announces " + std::to_string(total) +
                   " elements, its blocks hold " + std::to_string(read));
    tokens_.expect("$EndElements", "after the elements the section header counts");
  }

  // "entityDim entityTag elementType count", then one "tag node..." per element.
  std::size_t read_element_block(const TagRange& range) {
    const int dimension = tokens_.integer<int>("entity dimension", 0, 3);
    const std::size_t entity = entity_of_block(dimension, entity_tag());
    const int type_number = tokens_.integer<int>("element type", 1, std::numeric_limits<int>::max());
    const std::optional<ElementType> type = element_type(type_number);
    if (!type)
      tokens_.fail("element type " + std::to_string(type_number) + " is not one molmesh reads "
                   "(points, lines, triangles, quadrangles, tetrahedra, hexahedra, prisms, pyramids)");
    if (type->dimension != dimension)
      tokens_.fail("element type " + std::to_string(type_number) + " has dimension " +
                   std::to_string(type->dimension) + " but its block lies on an entity of dimension " +
                   std::to_string(dimension));
    const std::size_t count = tokens_.count("number of elements in the block");
    std::vector<std::size_t> nodes(type->nodes);
    for (std::size_t e = 0; e < count; ++e) {
      const std::size_t tag = tag_in(range, "element tag");
      for (std::size_t& node : nodes) node = defined_node(tag);
      keep_element(type_number, nodes, entity);
    }
    return count;
  }

  std::size_t defined_node(std::size_t element) {
    const std::size_t node = tokens_.count("node tag");
    if (!mesh_.nodes.count(node))
      tokens_.fail("element " + std::to_string(element) + " uses node " + std::to_string(node) +
                   ", which $Nodes does not define");
    return node;
  }

  // Second-order elements list their corners first.
  void keep_element(int type, const std::vector<std::size_t>& nodes, std::size_t entity) {
    if (type == gmsh_triangle || type == gmsh_triangle6)
      mesh_.triangles.push_back({{nodes[0], nodes[1], nodes[2]}, entity});
    else if (type == gmsh_tetrahedron || type == gmsh_tetrahedron10)
      mesh_.tetrahedra.push_back({{nodes[0], nodes[1], nodes[2], nodes[3]}, entity});
  }

  const std::string& text_;
  std::string path_;
  MshTokens tokens_;
  MshMesh mesh_;
  std::set<std::string> seen_;
  std::map<std::pair<int, int>, std::size_t> entity_index_;
  bool binary_ = false;  // the file type of $MeshFormat
};

// Whether `bytes` begin with a $MeshFormat whose version line gives file type 1 (binary).
bool declares_binary_msh(const std::string& bytes) {
  constexpr std::string_view header = "$MeshFormat";
  if (bytes.compare(0, header.size(), header) != 0) return false;
  std::size_t line = bytes.find('\n');
  if (line == std::string::npos) return false;
  const std::size_t end = bytes.find('\n', line + 1);
  std::istringstream version_line(bytes.substr(line + 1, end == std::string::npos ? std::string::npos : end - line - 1));
  std::string version;
  int file_type = 0;
  return bool(version_line >> version >> file_type) && file_type == 1;
}

}  // namespace

MshMesh read_msh_file(const std::string& path) {
  if (!std::filesystem::is_regular_file(path))
    throw InputError("cannot open mesh file " + path + ": no such file");
  std::string bytes = read_file_bytes(path);
  // A binary file's numbers may hold any byte, a carriage return among them.
  if (!declares_binary_msh(bytes)) normalize_line_endings(bytes);
  return MshParser(bytes, path).parse();
}

}  // namespace molmesh
