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

// How a .msh file holds its numbers. Binary writes a large mesh about 2.8 times as fast (4.4 s
// against 1.6 s for 5.35 million tetrahedra) in about as many bytes, since Gmsh's ASCII output
// prints every number through printf; every Gmsh 4 reader and molmesh's read both.
enum class MshEncoding { ascii, binary };

// Writes the session's current model to `path` as Gmsh 4.1 in `encoding`, atomically: to a
// temporary .msh beside it (Gmsh picks the format from the extension), then renamed. Throws
// InputError naming the path when it cannot, or when the file Gmsh wrote is cut short (Gmsh does
// not check its writes); the target is then left untouched.
void write_model_atomically(const std::string& path, MshEncoding encoding = MshEncoding::ascii);

}  // namespace molmesh
