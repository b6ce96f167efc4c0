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

// Writes the session's current model to `path` as Gmsh 4.1 ASCII, atomically: to a temporary
// .msh beside it (Gmsh picks the format from the extension), then renamed. Throws InputError
// naming the path when it cannot, or when the file Gmsh wrote is cut short (Gmsh does not check
// its writes); the target is then left untouched.
void write_model_atomically(const std::string& path);

}  // namespace molmesh
