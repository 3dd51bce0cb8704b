/* ----------------------------------------------------------------------
   DEMFEM package for LAMMPS: fix demfem -- the fix and fix_modify
   arguments (see doc/src/fix_demfem.rst).
   Every error here is raised on all ranks alike (error->all), also for a
   file read by rank 0 only: a rank-local error->one aborts through
   MPI_Abort, which loses the buffered screen and log output of a batch run.
------------------------------------------------------------------------- */

#include "fix_demfem.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "exceptions.h"
#include "update.h"
#include "utils.h"

#include "demfem_coupling.h"
#include "demfem_gmsh.h"
#include "demfem_mesh.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>
#include <vector>

using namespace LAMMPS_NS;

namespace {
int is_axis(const char *s)
{
  return (strcmp(s, "x") == 0 || strcmp(s, "y") == 0 || strcmp(s, "z") == 0);
}

const std::set<std::string> KEYWORDS = {
    "mesh", "subset", "material", "overlap", "particles", "weight", "mass", "damp", "quad",
    "inertia", "bc", "traction", "couple", "gravity", "body", "body_couple", "prestress",
    "dump_mesh", "contact_weight", "absorb"};
}    // namespace

bool FixDEMFEM::is_keyword(const std::string &word)
{
  return KEYWORDS.count(word) > 0;
}

/* ---------------------------------------------------------------------- */

void FixDEMFEM::parse_args(int narg, char **arg)
{
  inertia_factor = 0.4;
  damp = 0.0;
  absorb_gamma = 0.0;
  absorb_dir[0] = 1.0, absorb_dir[1] = absorb_dir[2] = 0.0;
  absorb_s0 = 0.0, absorb_s1 = 1.0;
  absorb_ramp = RAMP_CUBIC;
  mass_option = DEMFEM_MASS_CONSISTENT;
  quad_order = 2;
  wprofile = -1;
  contact_segment = 0;
  for (int &k : xyz_index) k = -1;
  ref_failed = 0;
  wdir[0] = 1.0, wdir[1] = wdir[2] = 0.0;
  ws0 = 0.0, ws1 = 1.0;
  dump_every = 0;
  gravity_fix = nullptr;
  gvec[0] = gvec[1] = gvec[2] = 0.0;
  have_body = 0;
  for (int k = 0; k < 6; k++) body_var[k] = -1, body_val[k] = 0.0;
  prestress_mode = PRESTRESS_NONE;
  litho_K0 = litho_s0 = litho_q = 0.0;
  sigma_measured_set = 0;
  prestress_linear = 0;
  for (double &v : sigma_measured) v = 0.0;
  for (double &v : prestress_val) v = 0.0;
  for (double &v : sigma0_covered) v = 0.0;
  balance_pending = 0;
  materials.clear();

  const int nrot = (dim == 2) ? 1 : 3;
  int iarg = 3;
  std::string last;    // the previous keyword and its values, for "unexpected value" errors
  while (iarg < narg) {
    const int start = iarg;
    const std::string kw = arg[iarg];
    if (kw == "mesh") {
      parse_mesh(iarg, narg, arg);
    } else if (kw == "subset") {
      if (!mesh_given) error->all(FLERR, "Fix demfem: subset needs the mesh keyword before it");
      parse_subsets(iarg, narg, arg);
    } else if (kw == "material") {
      parse_material(iarg, narg, arg);
    } else if (kw == "overlap" || kw == "particles") {
      if (iarg + 2 > narg) error->all(FLERR, "Fix demfem: {} needs a region ID", kw);
      (kw == "overlap" ? overlap_id : particles_id) = arg[iarg + 1];
      iarg += 2;
    } else if (kw == "weight") {
      if (iarg + 2 <= narg && strncmp(arg[iarg + 1], "v_", 2) == 0) {
        // weight v_name: resolved when the roles are set (setup_ref_formula)
        wprofile = WEIGHT_VARIABLE;
        wvar.var = arg[iarg + 1] + 2;
        if (wvar.var.empty()) error->all(FLERR, "Fix demfem: weight v_ needs a variable name");
        iarg += 2;
      } else {
        if (iarg + 7 > narg)
          error->all(FLERR, "Fix demfem: weight needs step|linear|cubic dx dy dz s0 s1, or v_name");
        if (strcmp(arg[iarg + 1], "step") == 0)
          wprofile = DEMFEM_WEIGHT_STEP;
        else if (strcmp(arg[iarg + 1], "linear") == 0)
          wprofile = DEMFEM_WEIGHT_LINEAR;
        else if (strcmp(arg[iarg + 1], "cubic") == 0)
          wprofile = DEMFEM_WEIGHT_CUBIC;
        else
          error->all(FLERR, "Fix demfem: unknown weight profile {} (step, linear, cubic or "
                     "v_name)", arg[iarg + 1]);
        for (int d = 0; d < 3; d++) wdir[d] = utils::numeric(FLERR, arg[iarg + 2 + d], false, lmp);
        ws0 = utils::numeric(FLERR, arg[iarg + 5], false, lmp);
        ws1 = utils::numeric(FLERR, arg[iarg + 6], false, lmp);
        if (dim == 2) wdir[2] = 0.0;
        if (wdir[0] * wdir[0] + wdir[1] * wdir[1] + wdir[2] * wdir[2] == 0.0)
          error->all(FLERR, "Fix demfem: weight direction must not be zero");
        if (!(ws0 < ws1)) error->all(FLERR, "Fix demfem: weight needs s0 < s1");
        iarg += 7;
      }
    } else if (kw == "contact_weight") {
      if (iarg + 2 > narg || (strcmp(arg[iarg + 1], "mean") && strcmp(arg[iarg + 1], "segment")))
        error->all(FLERR, "Fix demfem: contact_weight must be mean or segment{}",
                   iarg + 1 < narg ? fmt::format(", not {}", arg[iarg + 1]) : "");
      contact_segment = (strcmp(arg[iarg + 1], "segment") == 0);
      iarg += 2;
    } else if (kw == "mass") {
      if (iarg + 2 > narg) error->all(FLERR, "Fix demfem: mass needs consistent or lumped");
      if (strcmp(arg[iarg + 1], "consistent") == 0)
        mass_option = DEMFEM_MASS_CONSISTENT;
      else if (strcmp(arg[iarg + 1], "lumped") == 0)
        mass_option = DEMFEM_MASS_LUMPED;
      else
        error->all(FLERR, "Fix demfem: mass must be consistent or lumped, not {}", arg[iarg + 1]);
      iarg += 2;
    } else if (kw == "damp") {
      if (iarg + 2 > narg) error->all(FLERR, "Fix demfem: damp needs a value");
      damp = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (damp < 0.0) error->all(FLERR, "Fix demfem: damp must be >= 0");
      iarg += 2;
    } else if (kw == "absorb") {
      parse_absorb(iarg, narg, arg);
    } else if (kw == "quad") {
      if (iarg + 2 > narg) error->all(FLERR, "Fix demfem: quad needs an order");
      quad_order = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (kw == "inertia") {
      if (iarg + 2 > narg) error->all(FLERR, "Fix demfem: inertia needs sphere or disc");
      if (strcmp(arg[iarg + 1], "sphere") == 0)
        inertia_factor = 0.4;
      else if (strcmp(arg[iarg + 1], "disc") == 0)
        inertia_factor = 0.5;
      else
        error->all(FLERR, "Fix demfem: inertia must be sphere or disc");
      iarg += 2;
    } else if (kw == "bc") {
      // bc target disp|vel|rot v1 .. (NULL = not constrained)
      if (iarg + 3 > narg) error->all(FLERR, "Fix demfem: bc needs a target and disp|vel|rot");
      BC b;
      b.target = arg[iarg + 1];
      const std::string kind = arg[iarg + 2];
      if (kind == "disp" || kind == "vel") {
        b.hold = (kind == "disp") ? HOLD_VALUE : HOLD_VELOCITY;
        b.first_dof = 0;
        b.ncomp = dim;
      } else if (kind == "rot") {
        b.hold = HOLD_VALUE;
        b.first_dof = dim;
        b.ncomp = nrot;
      } else
        error->all(FLERR, "Fix demfem: bc kind must be disp, vel or rot, not {}", kind);
      if (iarg + 3 + b.ncomp > narg)
        error->all(FLERR, "Fix demfem: bc {} {} needs {} values", b.target, kind, b.ncomp);
      for (int k = 0; k < 3; k++) b.set[k] = 0, b.val[k] = 0.0;
      for (int k = 0; k < b.ncomp; k++) {
        if (strcmp(arg[iarg + 3 + k], "NULL") == 0) continue;
        b.set[k] = 1;
        b.val[k] = utils::numeric(FLERR, arg[iarg + 3 + k], false, lmp);
      }
      bcs.push_back(b);
      iarg += 3 + b.ncomp;
    } else if (kw == "traction" || kw == "couple") {
      Load l;
      l.couple = (kw == "couple");
      const int nv = l.couple ? nrot : dim;
      if (iarg + 2 + nv > narg)
        error->all(FLERR, "Fix demfem: {} needs a face set and {} values", kw, nv);
      l.set = arg[iarg + 1];
      for (int k = 0; k < 3; k++) l.val[k] = 0.0;
      for (int k = 0; k < nv; k++) l.val[k] = utils::numeric(FLERR, arg[iarg + 2 + k], false, lmp);
      loads.push_back(l);
      iarg += 2 + nv;
    } else if (kw == "gravity") {
      if (iarg + 2 > narg) error->all(FLERR, "Fix demfem: gravity needs the ID of a fix gravity");
      gravity_id = arg[iarg + 1];
      iarg += 2;
    } else if (kw == "body" || kw == "body_couple") {
      parse_body(iarg, narg, arg);
    } else if (kw == "prestress") {
      parse_prestress(iarg, narg, arg);
    } else if (kw == "dump_mesh") {
      if (iarg + 3 > narg) error->all(FLERR, "Fix demfem: dump_mesh needs N and a file name");
      dump_every = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (dump_every <= 0) error->all(FLERR, "Fix demfem: dump_mesh N must be > 0");
      dump_file = arg[iarg + 2];
      iarg += 3;
    } else if (!last.empty() && utils::is_double(kw)) {
      error->all(FLERR, "Fix demfem: unexpected value {} after '{}': too many values for that "
                 "keyword in {}d", kw, last, dim);
    } else
      error->all(FLERR, "Fix demfem: unknown keyword {}", kw);
    last.clear();
    for (int k = start; k < iarg; k++) last += (k > start ? " " : "") + std::string(arg[k]);
  }
  if (!mesh_given) error->all(FLERR, "Fix demfem: the mesh keyword is required");
  check_materials();
  if (overlap_id.empty()) error->all(FLERR, "Fix demfem: the overlap keyword is required");
  if (wprofile < 0) error->all(FLERR, "Fix demfem: the weight keyword is required");
  share_mesh_facts();
  check_sets();
  if (region_match(overlap_id, nullptr) < 0)
    error->all(FLERR, "Fix demfem: overlap region {} does not exist", overlap_id);
  if (!particles_id.empty() && region_match(particles_id, nullptr) < 0)
    error->all(FLERR, "Fix demfem: particles region {} does not exist", particles_id);
}

/* ----------------------------------------------------------------------
   the sets the keywords name exist (checked here, on the whole mesh; the
   first run reads them on each rank's held elements); the names of the node
   sets, which a bc target may be (else it is a region, which may be defined
   after the fix)
------------------------------------------------------------------------- */

void FixDEMFEM::check_sets()
{
  std::string problem, names;    // (rank 0's verdict; the node sets' names, one per line)
  if (comm->me == 0) {
    demfem_error err;
    int32_t n;
    const int32_t *ids;
    for (const Load &l : loads)
      if (problem.empty() && demfem_mesh_face_set(mesh, l.set.c_str(), &n, &ids, &err))
        problem = fmt::format("Fix demfem: {}: {}", l.couple ? "couple" : "traction", err.message);
    for (size_t s = 1; s < materials.size(); s++)
      if (problem.empty() && demfem_mesh_elem_set(mesh, materials[s].elem_set.c_str(), &n, &ids, &err))
        problem = fmt::format("Fix demfem: {}: {}", materials[s].what(), err.message);
    for (int i = 0; i < demfem_mesh_num_sets(mesh, DEMFEM_SET_NODE); i++)
      names += std::string(demfem_mesh_set_name(mesh, DEMFEM_SET_NODE, i)) + "\n";
  }
  error_at_min_tag(FLERR, problem.empty() ? MAXTAGINT : 0, problem);
  int len = (int) names.size();
  MPI_Bcast(&len, 1, MPI_INT, 0, world);
  names.resize(len);
  MPI_Bcast(&names[0], len, MPI_CHAR, 0, world);
  node_sets.clear();
  for (size_t at = 0, end; (end = names.find('\n', at)) != std::string::npos; at = end + 1)
    node_sets.insert(names.substr(at, end - at));
}

/* ----------------------------------------------------------------------
   rank 0 holds the whole mesh until the first run: its sizes, element type
   and checksum for every rank
------------------------------------------------------------------------- */

void FixDEMFEM::share_mesh_facts()
{
  int facts[4] = {0, 0, 0, 0};    // dimension, element type, nodes, elements
  if (comm->me == 0) {
    facts[0] = demfem_mesh_dim(mesh), facts[1] = demfem_mesh_elem_type(mesh);
    facts[2] = demfem_mesh_num_nodes(mesh), facts[3] = demfem_mesh_num_elems(mesh);
  }
  MPI_Bcast(facts, 4, MPI_INT, 0, world);
  if (facts[0] != dim)
    error->all(FLERR, "Fix demfem: the mesh is {}d ({} elements) but the simulation is {}d",
               facts[0], demfem_elem_name((demfem_elem_type) facts[1]), dim);
  mesh_type = facts[1];
  nn = facts[2];
  mesh_elems = facts[3];
  npe = demfem_elem_num_nodes((demfem_elem_type) mesh_type);
  mesh_hash = (comm->me == 0) ? mesh_checksum() : 0;
  MPI_Bcast(&mesh_hash, 1, MPI_UINT64_T, 0, world);
}

/* ----------------------------------------------------------------------
   mesh box T3|Q4|T4|H8 nx ny [nz] xlo xhi ylo yhi [zlo zhi]
        [grade gx gy [gz]]                        (last/first element size per axis)
        [grade x|y|z ratio lo|hi|both ...]        (coarsest/finest, finest at lo, hi, both)
   mesh gmsh file.msh
------------------------------------------------------------------------- */

void FixDEMFEM::parse_mesh(int &iarg, int narg, char **arg)
{
  if (mesh_given) error->all(FLERR, "Fix demfem: mesh given twice");
  if (iarg + 3 > narg) error->all(FLERR, "Fix demfem: mesh needs box ... or gmsh <file>");
  mesh_given = 1;
  // rank 0 makes the whole mesh (reads the file, or builds the box) and keeps it until the
  // first run, which sends each rank its piece; its verdict is raised on every rank
  demfem_error err;
  std::string problem;
  if (strcmp(arg[iarg + 1], "gmsh") == 0) {
    const std::string file = arg[iarg + 2];
    if (comm->me == 0 && demfem_gmsh_read(file.c_str(), &mesh, &err))
      problem = fmt::format("Fix demfem: cannot use mesh file {}: {}", file, err.message);
    error_at_min_tag(FLERR, problem.empty() ? MAXTAGINT : 0, problem);
    iarg += 3;
    return;
  }
  if (strcmp(arg[iarg + 1], "box") != 0)
    error->all(FLERR, "Fix demfem: mesh must be box or gmsh, not {}", arg[iarg + 1]);
  demfem_elem_type type = DEMFEM_Q4;    // (error->all does not return)
  const char *t = arg[iarg + 2];
  if (strcmp(t, "T3") == 0)
    type = DEMFEM_T3;
  else if (strcmp(t, "Q4") == 0)
    type = DEMFEM_Q4;
  else if (strcmp(t, "T4") == 0)
    type = DEMFEM_T4;
  else if (strcmp(t, "H8") == 0)
    type = DEMFEM_H8;
  else
    error->all(FLERR, "Fix demfem: element type must be T3, Q4, T4 or H8, not {}", t);
  int md = demfem_elem_dim(type);
  if (md != dim)
    error->all(FLERR, "Fix demfem: the mesh is {}d ({} elements) but the simulation is {}d", md,
               t, dim);
  iarg += 3;
  if (iarg + 3 * md > narg) error->all(FLERR, "Fix demfem: mesh box needs {} values", 3 * md);
  int32_t n[3] = {1, 1, 1};
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0}, grade[3] = {1, 1, 1};
  demfem_grade sides[3] = {{1.0, DEMFEM_GRADE_LO}, {1.0, DEMFEM_GRADE_LO}, {1.0, DEMFEM_GRADE_LO}};
  for (int d = 0; d < md; d++) n[d] = utils::inumeric(FLERR, arg[iarg + d], false, lmp);
  iarg += md;
  for (int d = 0; d < md; d++) {
    lo[d] = utils::numeric(FLERR, arg[iarg + 2 * d], false, lmp);
    hi[d] = utils::numeric(FLERR, arg[iarg + 2 * d + 1], false, lmp);
  }
  iarg += 2 * md;
  int by_side = 0;
  if (iarg + 1 < narg && strcmp(arg[iarg], "grade") == 0 && is_axis(arg[iarg + 1])) {
    by_side = 1;
    iarg++;
    while (iarg < narg && is_axis(arg[iarg])) {
      const int d = arg[iarg][0] - 'x';
      if (d >= md) error->all(FLERR, "Fix demfem: grade {}: the mesh is {}d", arg[iarg], md);
      if (iarg + 3 > narg) error->all(FLERR, "Fix demfem: grade {} needs a ratio and lo|hi|both", arg[iarg]);
      sides[d].ratio = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      const std::string side = arg[iarg + 2];
      if (side == "lo")
        sides[d].side = DEMFEM_GRADE_LO;
      else if (side == "hi")
        sides[d].side = DEMFEM_GRADE_HI;
      else if (side == "both")
        sides[d].side = DEMFEM_GRADE_BOTH;
      else
        error->all(FLERR, "Fix demfem: grade {} {}: the side must be lo, hi or both, not {}",
                   arg[iarg], arg[iarg + 1], side);
      iarg += 3;
    }
  } else if (iarg < narg && strcmp(arg[iarg], "grade") == 0) {
    if (iarg + 1 + md > narg) error->all(FLERR, "Fix demfem: grade needs {} values", md);
    for (int d = 0; d < md; d++) grade[d] = utils::numeric(FLERR, arg[iarg + 1 + d], false, lmp);
    iarg += 1 + md;
  }
  if (comm->me == 0 && (by_side ? demfem_mesh_create_box_graded(type, n, lo, hi, sides, &mesh, &err)
                                : demfem_mesh_create_box(type, n, lo, hi, grade, &mesh, &err)))
    problem = fmt::format("Fix demfem: mesh box: {}", err.message);
  error_at_min_tag(FLERR, problem.empty() ? MAXTAGINT : 0, problem);
}

// subset name parent x|y|z min max [x|y|z min max ...]: the part of the node and face set
// parent inside the box, as a new node and face set (a punch face, a loaded patch)
void FixDEMFEM::parse_subsets(int &iarg, int narg, char **arg)
{
  while (iarg < narg && strcmp(arg[iarg], "subset") == 0) {
    if (iarg + 6 > narg || !is_axis(arg[iarg + 3]))
      error->all(FLERR, "Fix demfem: subset needs a name, a parent set and x|y|z min max");
    const std::string name = arg[iarg + 1], parent = arg[iarg + 2];
    double lo[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}, hi[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL};
    iarg += 3;
    while (iarg < narg && is_axis(arg[iarg])) {
      const int d = arg[iarg][0] - 'x';
      if (d >= dim) error->all(FLERR, "Fix demfem: subset {}: axis {} in a {}d mesh", name, arg[iarg], dim);
      if (iarg + 3 > narg) error->all(FLERR, "Fix demfem: subset {} {} needs min and max", name, arg[iarg]);
      lo[d] = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      hi[d] = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      iarg += 3;
    }
    int32_t nnodes = 0, nfaces = 0;
    demfem_error err;
    std::string problem;    // (the mesh is rank 0's)
    if (comm->me == 0) {
      if (demfem_mesh_add_subset(mesh, name.c_str(), parent.c_str(), lo, hi, &nnodes, &nfaces, &err))
        problem = fmt::format("Fix demfem: subset {}: {}", name, err.message);
      else
        utils::logmesg(lmp, "Fix demfem {}: subset {} of {}: {} nodes, {} faces\n", id, name,
                       parent, nnodes, nfaces);
    }
    error_at_min_tag(FLERR, problem.empty() ? MAXTAGINT : 0, problem);
  }
}

/* ----------------------------------------------------------------------
   fix_modify ID node a comp value
   fix_modify ID affine G11 .. Gdd t1 .. td [phi ...]
   fix_modify ID vaffine ...
   fix_modify ID local_every N
------------------------------------------------------------------------- */

int FixDEMFEM::modify_param(int narg, char **arg) try
{
  if (strcmp(arg[0], "local_every") == 0) {
    if (narg < 2) error->all(FLERR, "fix_modify {} local_every needs a number of steps", id);
    local_freq = utils::inumeric(FLERR, arg[1], false, lmp);
    if (local_freq < 1) error->all(FLERR, "fix_modify {} local_every {}: must be >= 1", id, arg[1]);
    return 2;
  }
  if (strcmp(arg[0], "node") == 0) return modify_node(narg, arg);
  if (strcmp(arg[0], "affine") == 0 || strcmp(arg[0], "vaffine") == 0)
    return modify_affine(narg, arg);
  return 0;
} catch (LAMMPSException &) {
  flush_output(lmp);
  throw;
}

// one nodal DOF of a free node (a from 0, mesh order; comp ux uy [uz] phiz (2d) or phix phiy
// phiz (3d)), then refit
int FixDEMFEM::modify_node(int narg, char **arg)
{
  if (narg < 4) error->all(FLERR, "fix_modify {} node needs a node index, a component and a value", id);
  if (!built) error->all(FLERR, "fix_modify {} node: use it after a run (e.g. run 0)", id);
  const int a = utils::inumeric(FLERR, arg[1], false, lmp);
  if (a < 0 || a >= nn)
    error->all(FLERR, "fix_modify {} node: node {} is not in 0 .. {} (mesh order)", id, a, nn - 1);
  static const char *names2[3] = {"ux", "uy", "phiz"};
  static const char *names3[6] = {"ux", "uy", "uz", "phix", "phiy", "phiz"};
  int c = -1;
  for (int k = 0; k < ndof; k++)
    if (strcmp(arg[2], dim == 2 ? names2[k] : names3[k]) == 0) c = k;
  if (c < 0)
    error->all(FLERR, "fix_modify {} node: unknown component {} ({})", id, arg[2],
               dim == 2 ? "ux, uy or phiz" : "ux, uy, uz, phix, phiy or phiz");
  // the node's role and hold, from its owner
  const int r = stored_row(a);    // (its owner, the ranks with it in the halo, or every rank: Z)
  int mine[2] = {0, 0}, known[2];
  if (r >= 0 && r < nowned)
    mine[0] = (row_role[r] == DEMFEM_NODE_PRESCRIBED), mine[1] = row_hold[(size_t) r * ndof + c];
  MPI_Allreduce(mine, known, 2, MPI_INT, MPI_MAX, world);
  if (known[0])
    error->all(FLERR, "fix_modify {} node: node {} is prescribed by the particle fit", id, a);
  if (known[1] != HOLD_NONE)
    error->all(FLERR, "fix_modify {} node: {} of node {} is held by a bc", id, arg[2], a);
  const double value = utils::numeric(FLERR, arg[3], false, lmp);
  if (r >= 0) U[(size_t) r * ndof + c] = value;
  row_cache_node = -1;
  refit_positions();
  refresh_local_array();
  return 4;
}

// impose u = G Y + t on the free nodes and q = G X + t on the free particles (theta = phi;
// default phi = the macro-rotation, skew part of G), then refit; vaffine: the same for
// velocities (v, omega)
int FixDEMFEM::modify_affine(int narg, char **arg)
{
  const int vel = (strcmp(arg[0], "vaffine") == 0);
  const int nrot = ndof - dim;
  const int need = dim * dim + dim;
  if (narg < 1 + need) error->all(FLERR, "fix_modify {} {} needs {} values", id, arg[0], need);
  if (!built) error->all(FLERR, "fix_modify {} {}: use it after a run (e.g. run 0)", id, arg[0]);
  double G[3][3] = {{0}}, t[3] = {0}, phi[3] = {0};
  int k = 1;
  for (int i = 0; i < dim; i++)
    for (int j = 0; j < dim; j++) G[i][j] = utils::numeric(FLERR, arg[k++], false, lmp);
  for (int i = 0; i < dim; i++) t[i] = utils::numeric(FLERR, arg[k++], false, lmp);
  if (narg >= k + nrot) {
    for (int i = 0; i < nrot; i++) phi[i] = utils::numeric(FLERR, arg[k++], false, lmp);
  } else if (dim == 2)
    phi[0] = 0.5 * (G[1][0] - G[0][1]);
  else {
    phi[0] = 0.5 * (G[2][1] - G[1][2]);
    phi[1] = 0.5 * (G[0][2] - G[2][0]);
    phi[2] = 0.5 * (G[1][0] - G[0][1]);
  }
  const int used = k;
  std::vector<double> &Z = vel ? V : U;
  const int nrow = (int) zslot.size();
  for (int r = 0; r < nrow; r++) {    // (the stored rows)
    if (row_role[r] == DEMFEM_NODE_PRESCRIBED) continue;
    const double *Y = &row_X[(size_t) r * dim];
    for (int i = 0; i < dim; i++) {
      double u = t[i];
      for (int j = 0; j < dim; j++) u += G[i][j] * Y[j];
      Z[(size_t) r * ndof + i] = u;
    }
    for (int i = 0; i < nrot; i++) Z[(size_t) r * ndof + dim + i] = phi[i];
  }
  row_cache_node = -1;
  double **x = atom->x;
  double **v = atom->v;
  double **omega = atom->omega;
  imageint *image = atom->image;
  for (int i = 0; i < atom->nlocal; i++) {
    if (role[i] != ROLE_FREE && role[i] != ROLE_FIT) continue;
    double xu[3];
    domain->unmap(x[i], image[i], xu);
    for (int a = 0; a < dim; a++) {
      double q = t[a];
      for (int b = 0; b < dim; b++) q += G[a][b] * pa[i][PA_X + b];
      if (vel)
        v[i][a] = q;
      else
        x[i][a] += pa[i][PA_X + a] + q - xu[a];
    }
    double *th = vel ? omega[i] : &pa[i][PA_THETA];
    if (dim == 2)
      th[2] = phi[0];
    else
      for (int a = 0; a < 3; a++) th[a] = phi[a];
  }
  apply_bc_values();
  if (vel)
    refit_velocities();
  else
    refit_positions();
  refresh_local_array();
  return used;
}
