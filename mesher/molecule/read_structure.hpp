#pragma once
// Reading PDB, PQR and mmCIF files (plain or gzipped, LF or CRLF) into a Molecule.
//
// PDB and mmCIF go through gemmi; PQR (whitespace-separated, with or without a chain id, as APBS
// and pdb2pqr write it) has its own reader because gemmi does not know it. PQR files carry
// their own radii and charges; PDB and mmCIF atoms get radii from radii.hpp.
//
// Every failure throws InputError with a message naming the file (and the line where one is at
// fault) and what to do about it.

#include <string>
#include <vector>

#include "mesher/molecule/molecule.hpp"

namespace molmesh {

enum class StructureFormat { automatic, pdb, pqr, mmcif };

struct ReadOptions {
  StructureFormat format = StructureFormat::automatic;  // automatic: from the file name
  int model = 1;                // 1-based model number in multi-model files
  bool drop_water = false;
  bool drop_hydrogens = false;
  bool drop_hetatm = false;
  std::vector<std::string> chains;  // keep only these chains; empty keeps all
};

// Parses "pdb", "pqr", "mmcif"/"cif" or "auto"; throws InputError otherwise.
StructureFormat parse_structure_format(const std::string& name);

// The format implied by a file name (.pdb/.ent, .pqr, .cif/.mmcif, each optionally .gz).
// Throws InputError for any other name.
StructureFormat format_from_file_name(const std::string& path);

// Reads a structure file. Throws InputError on unreadable, malformed or empty input.
Molecule read_structure(const std::string& path, const ReadOptions& options = {});

// Same, from text already in memory (decompressed); `source` names it in messages.
Molecule read_structure_from_text(std::string text, const std::string& source,
                                  StructureFormat format, const ReadOptions& options = {});

}  // namespace molmesh
