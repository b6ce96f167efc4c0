#include "solver_loader.hpp"

#include <dlfcn.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace molmesh::cli {

namespace {

std::vector<std::filesystem::path> module_candidates() {
  std::error_code error;
  const std::filesystem::path executable = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) return {};
  const std::filesystem::path folder = executable.parent_path();
  return {folder / "molmesh_solver.so", folder.parent_path() / "lib" / "molmesh" / "molmesh_solver.so"};
}

const SolverModule& load_solver_module() {
  std::string tried;
  for (const std::filesystem::path& candidate : module_candidates()) {
    tried += (tried.empty() ? "" : ", ") + candidate.string();
    if (!std::filesystem::exists(candidate)) continue;
    // RTLD_GLOBAL: Open MPI, which the solver brings, loads its own plug-ins, and those look for
    // its symbols in the global scope.
    void* library = ::dlopen(candidate.c_str(), RTLD_NOW | RTLD_GLOBAL);
    if (!library) throw std::runtime_error("cannot load the solver module " + candidate.string() + ": " + ::dlerror());
    void* entry = ::dlsym(library, "molmesh_solver_module");
    if (!entry) throw std::runtime_error("the solver module " + candidate.string() + " lacks molmesh_solver_module()");
    const SolverModule* module = reinterpret_cast<const SolverModule* (*)()>(entry)();
    if (module->version != SolverModule::interface_version)
      throw std::runtime_error("the solver module " + candidate.string() + " is from another build of molmesh; reinstall it");
    return *module;
  }
  throw std::runtime_error("cannot find the solver module molmesh_solver.so (tried " + tried +
                           "); build the target molmesh_solver_module, or reinstall molmesh");
}

}  // namespace

const SolverModule& solver() {
  static const SolverModule& module = load_solver_module();
  return module;
}

}  // namespace molmesh::cli
