#include "mesher/tetmesh/active_sites.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <set>

#include "mesher/core/error.hpp"
#include "mesher/core/mesh_ids.hpp"

namespace molmesh {

namespace {

const char* const expected_forms =
    "expected all, sphere:x,y,z,r (Å) or residues:[CHAIN:]N1,N2,... (ranges N1-N2 allowed)";

InputError bad_spec(const std::string& option, const std::string& spec, const std::string& problem) {
  return InputError(option + " '" + spec + "': " + problem + "; " + expected_forms);
}

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = text.find(separator, start);
    parts.push_back(text.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) return parts;
    start = end + 1;
  }
}

double parse_real(const std::string& option, const std::string& spec, const std::string& field) {
  if (field.empty()) throw bad_spec(option, spec, "empty number");
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(field.c_str(), &end);
  if (end != field.c_str() + field.size() || errno == ERANGE || !std::isfinite(value))
    throw bad_spec(option, spec, "'" + field + "' is not a number");
  return value;
}

int parse_integer(const std::string& option, const std::string& spec, const std::string& field) {
  if (field.empty()) throw bad_spec(option, spec, "empty residue number");
  char* end = nullptr;
  errno = 0;
  const long value = std::strtol(field.c_str(), &end, 10);
  if (end != field.c_str() + field.size() || errno == ERANGE || value < -999999 || value > 9999999)
    throw bad_spec(option, spec, "'" + field + "' is not a residue number");
  return int(value);
}

}  // namespace

ActiveSiteSpec parse_active_site(const std::string& spec, const std::string& option) {
  ActiveSiteSpec site;
  site.text = spec;
  if (spec == "all") return site;
  const std::size_t colon = spec.find(':');
  if (colon == std::string::npos) throw bad_spec(option, spec, "unknown kind");
  const std::string kind = spec.substr(0, colon), rest = spec.substr(colon + 1);
  if (kind == "sphere") {
    site.kind = ActiveSiteSpec::Kind::sphere;
    const std::vector<std::string> fields = split(rest, ',');
    if (fields.size() != 4) throw bad_spec(option, spec, "a sphere needs four numbers x,y,z,r");
    for (int k = 0; k < 3; ++k) site.center[k] = parse_real(option, spec, fields[std::size_t(k)]);
    site.radius = parse_real(option, spec, fields[3]);
    if (!(site.radius > 0.0)) throw bad_spec(option, spec, "the sphere's radius must be positive");
    return site;
  }
  if (kind == "residues") {
    site.kind = ActiveSiteSpec::Kind::residues;
    std::string list = rest;
    const std::size_t chain_colon = rest.find(':');
    if (chain_colon != std::string::npos) {
      site.any_chain = false;
      site.chain = rest.substr(0, chain_colon);
      list = rest.substr(chain_colon + 1);
      if (site.chain.empty()) throw bad_spec(option, spec, "empty chain name before ':'");
    }
    if (list.empty()) throw bad_spec(option, spec, "no residue numbers");
    std::set<int> residues;
    for (const std::string& field : split(list, ',')) {
      // A '-' after the first character separates a range; a leading one is a sign.
      const std::size_t dash = field.find('-', 1);
      if (dash == std::string::npos) {
        residues.insert(parse_integer(option, spec, field));
        continue;
      }
      const int first = parse_integer(option, spec, field.substr(0, dash)), last = parse_integer(option, spec, field.substr(dash + 1));
      if (last < first) throw bad_spec(option, spec, "range '" + field + "' ends before it starts");
      if (last - first > 100000) throw bad_spec(option, spec, "range '" + field + "' is too long");
      for (int r = first; r <= last; ++r) residues.insert(r);
    }
    site.residues.assign(residues.begin(), residues.end());
    return site;
  }
  throw bad_spec(option, spec, "unknown kind '" + kind + "'");
}

bool residues_select_atom(const ActiveSiteSpec& spec, const Atom& atom) {
  return (spec.any_chain || atom.chain == spec.chain) &&
         std::binary_search(spec.residues.begin(), spec.residues.end(), atom.residue_number);
}

std::vector<int> mark_active_sites(const TriangleMesh& surface, const std::vector<ActiveSiteSpec>& sites,
                                   const Molecule& molecule, const std::vector<std::size_t>& owners) {
  std::vector<int> ids(surface.triangles.size(), mesh_ids::molecular_surface);
  std::vector<bool> taken(surface.triangles.size(), false);
  for (std::size_t s = 0; s < sites.size(); ++s) {
    const ActiveSiteSpec& site = sites[s];
    std::vector<bool> vertex_in(surface.vertices.size(), false);
    if (site.kind == ActiveSiteSpec::Kind::all) {
      std::fill(vertex_in.begin(), vertex_in.end(), true);
    } else if (site.kind == ActiveSiteSpec::Kind::sphere) {
      for (std::size_t v = 0; v < surface.vertices.size(); ++v)
        vertex_in[v] = (surface.vertices[v] - site.center).norm() <= site.radius;
    } else {
      if (owners.size() != surface.vertices.size())
        throw std::invalid_argument("mark_active_sites: one owning atom per surface vertex expected");
      bool chain_present = site.any_chain;
      for (const Atom& atom : molecule.atoms) chain_present = chain_present || atom.chain == site.chain;
      if (!chain_present) throw InputError("--active-site '" + site.text + "': the structure has no chain '" + site.chain + "'");
      for (std::size_t v = 0; v < surface.vertices.size(); ++v)
        vertex_in[v] = residues_select_atom(site, molecule.atoms[owners[v]]);
    }
    std::size_t selected = 0;
    for (std::size_t f = 0; f < surface.triangles.size(); ++f) {
      const auto& t = surface.triangles[f];
      if (taken[f] || !(vertex_in[t[0]] && vertex_in[t[1]] && vertex_in[t[2]])) continue;
      ids[f] = mesh_ids::first_active_site + int(s);
      taken[f] = true;
      ++selected;
    }
    if (selected == 0)
      throw InputError("--active-site '" + site.text + "' (site " + std::to_string(s) +
                       ") selects no molecular surface triangle" +
                       (s > 0 ? " not already taken by an earlier site" : "") +
                       "; check its position and size, or its residue numbers and chain");
  }
  return ids;
}

}  // namespace molmesh
