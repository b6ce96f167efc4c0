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

// Elements of Gmsh's `type` for entity `entity`, staged as they come and handed to Gmsh in
// batches of gmsh_elements_per_call; tagged from next_element on, their corners 0-based as
// add_gmsh_nodes numbers them. finish() hands over the last batch.
class GmshElementBatches {
 public:
  // `expected`: about how many elements will come, to size the batch at once.
  GmshElementBatches(int entity, int type, std::size_t corners, std::size_t& next_element, std::size_t expected);
  template <std::size_t Corners>
  void add(const std::array<int, Corners>& corners) {
    tags_.push_back(next_element_++);
    for (int c : corners) nodes_.push_back(std::size_t(c) + 1);
    if (tags_.size() == gmsh_elements_per_call) hand_over();
  }
  void finish() {
    if (!tags_.empty()) hand_over();
  }

 private:
  void hand_over();
  int entity_, type_;
  std::size_t& next_element_;
  std::vector<std::size_t> tags_, nodes_;
};

// Adds the `elements` that `keep` selects to entity `entity` as elements of Gmsh's `type`, as
// GmshElementBatches stages them.
template <std::size_t Corners, class Keep>
void add_gmsh_elements(int entity, int type, const std::vector<std::array<int, Corners>>& elements, Keep keep,
                       std::size_t& next_element) {
  GmshElementBatches batches(entity, type, Corners, next_element, elements.size());
  for (std::size_t e = 0; e < elements.size(); ++e)
    if (keep(e)) batches.add(elements[e]);
  batches.finish();
}

}  // namespace molmesh
