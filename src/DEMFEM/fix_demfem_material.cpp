/* ----------------------------------------------------------------------
   DEMFEM package for LAMMPS: fix demfem -- the continuum's materials: the
   material keywords (constants, material files, element sets, constants as
   formulas of the reference position), and the FE models made from them
   (see doc/src/fix_demfem.rst).  A layered or graded continuum has one
   material per element; the constants of a formula are taken at the
   element's centroid in the reference configuration.
------------------------------------------------------------------------- */

#include "fix_demfem.h"

#include "comm.h"
#include "error.h"
#include "text_file_reader.h"
#include "tokenizer.h"
#include "update.h"
#include "utils.h"

#include "demfem_mesh.h"
#include "demfem_partition.h"
#include "demfem_weighted_fe.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>

using namespace LAMMPS_NS;

namespace {
struct MaterialConstant {
  const char *name;
  double demfem_material::*field;
};
const MaterialConstant MATERIAL_CONSTANTS[] = {
    {"lambda", &demfem_material::lambda}, {"mu", &demfem_material::mu},
    {"kappa", &demfem_material::kappa},   {"alpha", &demfem_material::alpha},
    {"beta", &demfem_material::beta},     {"gamma", &demfem_material::gamma},
    {"rho", &demfem_material::rho},       {"j", &demfem_material::j}};
constexpr int NCONST = sizeof(MATERIAL_CONSTANTS) / sizeof(MATERIAL_CONSTANTS[0]);
const char *MATERIAL_NAMES = "lambda mu kappa alpha beta gamma rho j";

int material_index(const std::string &name)
{
  for (int k = 0; k < NCONST; k++)
    if (name == MATERIAL_CONSTANTS[k].name) return k;
  return -1;
}
}    // namespace

// "material" or "material for elements SET", for messages
std::string FixDEMFEM::MaterialSpec::what() const
{
  return elem_set.empty() ? "material" : fmt::format("material for elements {}", elem_set);
}

/* ----------------------------------------------------------------------
   material file [elements SET]
   material lambda L mu M kappa K [alpha A] beta B [gamma G] rho R j J [elements SET]
   (each value a number or v_name)
------------------------------------------------------------------------- */

void FixDEMFEM::parse_material(int &iarg, int narg, char **arg)
{
  if (iarg + 2 > narg) error->all(FLERR, "Fix demfem: material needs a file or constants");
  MaterialSpec spec;
  for (int k = 0; k < NCONST; k++) spec.constants.*MATERIAL_CONSTANTS[k].field = std::nan("");
  spec.constants.alpha = spec.constants.gamma = 0.0;    // default 0 (unused in 2d)
  if (material_index(arg[iarg + 1]) < 0) {
    spec.source = fmt::format("file {}", arg[iarg + 1]);
    read_material_file(arg[iarg + 1], spec.constants);
    iarg += 2;
  } else {
    spec.source = "constants";
    iarg++;
    std::set<std::string> given;
    while (iarg < narg) {
      const std::string key = arg[iarg];
      const int k = material_index(key);
      if (k < 0) {
        if (key == "elements" || is_keyword(key)) break;
        error->all(FLERR, "Fix demfem: unknown material constant {} (the constants are {})", key,
                   MATERIAL_NAMES);
      }
      if (iarg + 2 > narg) error->all(FLERR, "Fix demfem: material constant {} has no value", key);
      if (!given.insert(key).second)
        error->all(FLERR, "Fix demfem: material constant {} given twice", key);
      if (strncmp(arg[iarg + 1], "v_", 2) == 0) {
        // a formula of the reference position: resolved at the first run (make_models)
        spec.var[k].var = arg[iarg + 1] + 2;
        if (spec.var[k].var.empty())
          error->all(FLERR, "Fix demfem: material constant {}: v_ needs a variable name", key);
      } else
        spec.constants.*MATERIAL_CONSTANTS[k].field =
            utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    }
  }
  if (iarg < narg && strcmp(arg[iarg], "elements") == 0) {
    if (iarg + 2 > narg) error->all(FLERR, "Fix demfem: material ... elements needs a set name");
    spec.elem_set = arg[iarg + 1];
    iarg += 2;
  }
  for (int k = 0; k < NCONST; k++)
    if (std::isnan(spec.constants.*MATERIAL_CONSTANTS[k].field) && spec.var[k].var.empty())
      error->all(FLERR, "Fix demfem: {} ({}): constant {} is missing", spec.what(), spec.source,
                 MATERIAL_CONSTANTS[k].name);
  materials.push_back(spec);
}

/* ----------------------------------------------------------------------
   after the arguments: one material for every element (first in the list),
   element sets at most once each, constant materials positive definite
------------------------------------------------------------------------- */

void FixDEMFEM::check_materials()
{
  if (materials.empty()) error->all(FLERR, "Fix demfem: the material keyword is required");
  auto whole = std::stable_partition(materials.begin(), materials.end(),
                                     [](const MaterialSpec &s) { return s.elem_set.empty(); });
  if (whole == materials.begin())
    error->all(FLERR, "Fix demfem: every material keyword names an element set; one material "
               "(without 'elements') must cover the whole mesh");
  if (whole - materials.begin() > 1)
    error->all(FLERR, "Fix demfem: material given twice for the whole mesh (a material for part "
               "of it needs 'elements SET')");
  std::set<std::string> sets;
  for (const MaterialSpec &s : materials) {
    if (!s.elem_set.empty() && !sets.insert(s.elem_set).second)
      error->all(FLERR, "Fix demfem: two materials for elements {}", s.elem_set);
    int has_var = 0;
    for (const RefFormula &rf : s.var) has_var |= !rf.var.empty();
    demfem_error err;
    if (!has_var && demfem_material_check(&s.constants, dim, 1, &err))
      error->all(FLERR, "Fix demfem: {}: {}", s.what(), err.message);
  }
}

/* ----------------------------------------------------------------------
   material file: "# comment", "name value" lines for the 8 constants, an
   optional "units style" line.  Read by rank 0; its verdict (an error
   message, or none) is broadcast, so that every rank raises it.
------------------------------------------------------------------------- */

void FixDEMFEM::read_material_file(const std::string &file, demfem_material &m)
{
  std::string problem;
  if (comm->me == 0) {
    FILE *fp = utils::open_potential(file, lmp, nullptr);
    if (!fp)
      problem = fmt::format("cannot open material file {}", file);
    else {
      problem = read_material_lines(fp, file, m);
      fclose(fp);
    }
  }
  error_at_min_tag(FLERR, problem.empty() ? MAXTAGINT : 0, "Fix demfem: " + problem);
  for (const MaterialConstant &c : MATERIAL_CONSTANTS) MPI_Bcast(&(m.*c.field), 1, MPI_DOUBLE, 0, world);
  for (const MaterialConstant &c : MATERIAL_CONSTANTS)
    if (std::isnan(m.*c.field))
      error->all(FLERR, "Fix demfem: material file {} lacks constant {}", file, c.name);
}

// the constants of an open material file into m; returns what is wrong with it, or ""
std::string FixDEMFEM::read_material_lines(FILE *fp, const std::string &file, demfem_material &m)
{
  std::set<std::string> given;
  try {
    TextFileReader reader(fp, "demfem material");
    reader.ignore_comments = true;
    char *line;
    while ((line = reader.next_line())) {
      ValueTokenizer vt(line);
      if (!vt.has_next()) continue;
      const std::string key = vt.next_string();
      const int k = material_index(key);
      if (!vt.has_next()) return fmt::format("material file {}: {} has no value", file, key);
      if (key == "units") {
        const std::string u = vt.next_string();
        if (u != update->unit_style)
          return fmt::format("material file {} is for units {}, the simulation uses {}", file, u,
                             update->unit_style);
      } else if (k < 0) {
        return fmt::format("material file {}: unknown constant {} (the constants are {})", file,
                           key, MATERIAL_NAMES);
      } else if (!given.insert(key).second) {
        return fmt::format("material file {}: constant {} is given twice", file, key);
      } else
        m.*MATERIAL_CONSTANTS[k].field = vt.next_double();
    }
  } catch (std::exception &e) {    // a malformed number (TokenizerException) or line
    return fmt::format("material file {}: {}", file, e.what());
  }
  return "";
}

/* ----------------------------------------------------------------------
   the materials of the held elements, at the first run (the formulas'
   variables may be defined after the fix), in the local order; empty when
   one constant material covers the mesh.  An element's material is the
   whole mesh's, then that of each element set containing it, in the order
   given (a later set wins); formulas are evaluated at the element's
   reference centroid.  Sets uniform_rho.  Collective.
------------------------------------------------------------------------- */

std::vector<demfem_material> FixDEMFEM::held_materials()
{
  const int32_t ne = part ? demfem_partition_num_elems(part) : 0;
  const int32_t *held = ne ? demfem_partition_elems(part) : nullptr;
  std::vector<int> spec_of(ne, 0);
  demfem_error err;
  for (size_t s = 1; s < materials.size(); s++) {    // (the sets exist: check_sets)
    int32_t n = 0;
    const int32_t *elems = nullptr;
    if (lmesh) demfem_mesh_elem_set(lmesh, materials[s].elem_set.c_str(), &n, &elems, nullptr);
    for (int32_t i = 0; i < n; i++) spec_of[elems[i]] = (int) s;
  }
  int any_var = 0;
  for (size_t s = 0; s < materials.size(); s++)
    for (int k = 0; k < NCONST; k++)
      if (!materials[s].var[k].var.empty()) {
        any_var = 1;
        setup_ref_formula(materials[s].var[k],
                          fmt::format("{} constant {}", materials[s].what(), MATERIAL_CONSTANTS[k].name),
                          fmt::format("mat{}_{}", s, MATERIAL_CONSTANTS[k].name));
      }
  const bool elem_materials = (materials.size() > 1 || any_var);
  std::vector<demfem_material> table;
  uniform_rho = materials[0].constants.rho;
  if (!elem_materials) return table;

  table.resize(ne);
  const double *Y = lmesh ? demfem_mesh_coords(lmesh) : nullptr;
  const int32_t *conn = lmesh ? demfem_mesh_connectivity(lmesh) : nullptr;
  const unsigned char *counted = ne ? demfem_partition_elem_counted(part) : nullptr;
  tagint bad = MAXTAGINT;    // the lowest-numbered element with a bad material
  std::string msg;
  double range[4] = {INFINITY, INFINITY, INFINITY, INFINITY};    // min M, -max M, min rho, -max rho
  for (int32_t e = 0; e < ne; e++) {
    const MaterialSpec &spec = materials[spec_of[e]];
    double Xc[3] = {0.0, 0.0, 0.0};
    for (int a = 0; a < npe; a++)
      for (int d = 0; d < dim; d++) Xc[d] += Y[(size_t) conn[(size_t) e * npe + a] * dim + d] / npe;
    demfem_material &m = table[e];
    m = spec.constants;
    std::string problem;
    for (int k = 0; k < NCONST && problem.empty(); k++) {
      if (spec.var[k].var.empty()) continue;
      std::string why;
      const double v = eval_ref_formula(spec.var[k], Xc, &why);
      if (!std::isfinite(v))
        problem = fmt::format("Fix demfem: {} constant {} (variable {}) {} at the centroid ({}, "
                              "{}, {}) of element {}", spec.what(), MATERIAL_CONSTANTS[k].name,
                              spec.var[k].var, why.empty() ? fmt::format("is {}", v)
                                                           : "cannot be evaluated: " + why,
                              Xc[0], Xc[1], Xc[2], held[e]);
      m.*MATERIAL_CONSTANTS[k].field = v;
    }
    if (problem.empty() && demfem_material_check(&m, dim, 1, &err))
      problem = fmt::format("Fix demfem: {} at element {} (centroid ({}, {}, {})): {}", spec.what(),
                            held[e], Xc[0], Xc[1], Xc[2], err.message);
    if (!problem.empty()) {    // (the first on this rank: the ids increase)
      bad = held[e], msg = problem;
      break;
    }
    if (!counted[e]) continue;
    const double M = m.lambda + 2.0 * m.mu + m.kappa;    // the P-wave modulus
    range[0] = std::min(range[0], M), range[1] = std::min(range[1], -M);
    range[2] = std::min(range[2], m.rho), range[3] = std::min(range[3], -m.rho);
  }
  error_at_min_tag(FLERR, bad, msg);
  MPI_Allreduce(MPI_IN_PLACE, range, 4, MPI_DOUBLE, MPI_MIN, world);
  uniform_rho = (range[2] == -range[3]) ? range[2] : std::nan("");
  if (comm->me == 0)
    utils::logmesg(lmp, "Fix demfem {}: a material per element ({} material keywords{}): "
                   "lambda + 2 mu + kappa from {:.6g} to {:.6g}, rho {}\n", id, materials.size(),
                   any_var ? ", formulas at the element centroids" : "", range[0], -range[1],
                   std::isnan(uniform_rho) ? "varies" : fmt::format("{:.6g}", uniform_rho));
  return table;
}
