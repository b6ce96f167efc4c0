#pragma once
// The structure readers (PDB, mmCIF, PQR) as `molmesh mesh FILE --format F` reaches them:
// read_structure on a file, so gzip input and line-ending handling are covered too.

#include <cmath>
#include <string>

#include "fuzz/fuzz_input.hpp"
#include "mesher/molecule/read_structure.hpp"

namespace molmesh::fuzz {

// What read_structure promises about a molecule it returns.
inline void check_molecule(const Molecule& molecule) {
  if (molecule.atoms.empty()) report_finding("read_structure returned a molecule without atoms");
  for (const Atom& atom : molecule.atoms)
    if (!atom.position.allFinite() || !std::isfinite(atom.charge) || !(atom.radius >= 0.0) ||
        !std::isfinite(atom.radius))
      report_finding("read_structure returned " + describe_atom(atom) + " with a non-finite value");
}

inline void fuzz_structure(const std::uint8_t* data, std::size_t size, StructureFormat format,
                           const char* extension) {
  static InputFile file(extension);
  const std::string& path = file.write(data, size);
  ReadOptions options;
  options.format = format;
  expect_result_or_input_error(path, [&] { check_molecule(read_structure(path, options)); });
}

}  // namespace molmesh::fuzz
