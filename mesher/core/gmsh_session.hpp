#pragma once
// The Gmsh SDK keeps one global model per process. A GmshSession serialises its use across
// threads and initialises it quietly for the session's lifetime.

#include <mutex>
#include <string>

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

}  // namespace molmesh
