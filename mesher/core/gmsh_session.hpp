#pragma once
// The Gmsh SDK keeps one global model per process. A GmshSession serialises its use across
// threads and initialises it quietly for the session's lifetime.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstddef>
#include <mutex>
#include <string>
#include <vector>

namespace molmesh {

class GmshSession {
 public:
  GmshSession();
  ~GmshSession();
  GmshSession(const GmshSession&) = delete;
  GmshSession& operator=(const GmshSession&) = delete;

 private:
  std::unique_lock<std::mutex> lock_;
};

// How a .msh file holds its numbers. Gmsh's ASCII output prints every number through printf, at
// 16 significant digits; binary keeps the doubles, in about as many bytes, and gmsh::write takes
// 1.6 s for 5.35 million tetrahedra against 4.4 s. Every Gmsh 4 reader, and molmesh's, reads both.
enum class MshEncoding { ascii, binary };

// Writes the session's current model to `path` as Gmsh 4.1 in `encoding`, atomically: to a
// temporary .msh beside it (Gmsh picks the format from the extension), then renamed. Throws
// InputError naming the path when it cannot, or when the file Gmsh wrote is cut short (Gmsh does
// not check its writes); the target is then left untouched.
void write_model_atomically(const std::string& path, MshEncoding encoding = MshEncoding::ascii);

// Adds `points` to the session's model as the nodes of entity (dim, entity), tagged 1, 2, ... in
// their order, so that an element's 0-based corner c is node c + 1.
void add_gmsh_nodes(int dim, int entity, const std::vector<Eigen::Vector3d>& points);

// Elements handed to Gmsh per call. Gmsh appends each call's elements to the entity's, so the
// file is the same as from one call, and the tags and node lists staged for it stay small beside
// Gmsh's own copy of the mesh: a region of 14 million tetrahedra staged at once took 575 MB.
constexpr std::size_t gmsh_elements_per_call = std::size_t(1) << 20;

// One call's elements of `type`: their tags, and their nodes' tags, as many per element as `type`
// has corners.
void add_gmsh_element_batch(int entity, int type, const std::vector<std::size_t>& tags,
                            const std::vector<std::size_t>& nodes);

// Adds the `elements` (corners 0-based, as add_gmsh_nodes numbers them) that `keep` selects to
// entity `entity` as elements of Gmsh's `type`, tagged from next_element on, in batches of
// gmsh_elements_per_call.
template <std::size_t Corners, class Keep>
void add_gmsh_elements(int entity, int type, const std::vector<std::array<int, Corners>>& elements, Keep keep,
                       std::size_t& next_element) {
  std::vector<std::size_t> tags, nodes;
  tags.reserve(std::min(elements.size(), gmsh_elements_per_call));
  nodes.reserve(Corners * tags.capacity());
  auto hand_over = [&] {
    add_gmsh_element_batch(entity, type, tags, nodes);
    tags.clear();
    nodes.clear();
  };
  for (std::size_t e = 0; e < elements.size(); ++e) {
    if (!keep(e)) continue;
    tags.push_back(next_element++);
    for (int c : elements[e]) nodes.push_back(std::size_t(c) + 1);
    if (tags.size() == gmsh_elements_per_call) hand_over();
  }
  if (!tags.empty()) hand_over();
}

}  // namespace molmesh
