#include "mesher/core/gmsh_session.hpp"

#include <gmsh.h>

namespace molmesh {

namespace {
std::mutex& gmsh_mutex() {
  static std::mutex mutex;
  return mutex;
}
}  // namespace

GmshSession::GmshSession() : lock_(gmsh_mutex()) {
  gmsh::initialize(0, nullptr, false);
  gmsh::option::setNumber("General.Terminal", 0);
}

GmshSession::~GmshSession() { gmsh::finalize(); }

}  // namespace molmesh
