/* ----------------------------------------------------------------------
   DEMFEM package for LAMMPS: fix demfem -- body forces and the initial
   stress of the continuum, and the balance of the reference state
   (doc/src/demfem_formulation.rst, section 16).

   An external field is partitioned like the kinetic energy: the particles
   carry w of it, the continuum 1 - w.  Gravity comes from one fix gravity,
   which acts on the particles with their whole mass before fix demfem's
   post_force; this fix takes (1 - w) m g off each of them and puts
   int (1 - w) rho g N_a on the nodes.  Body force and couple densities act
   on the continuum only.  The initial stress sigma0 adds the constant nodal
   force F0 = int (1 - w) B^T sigma0 dV (linear theory).
------------------------------------------------------------------------- */

#include "fix_demfem.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "input.h"
#include "modify.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include "pair_demfem_granular.h"

#include "demfem_coupling.h"
#include "demfem_element.h"
#include "demfem_locate.h"
#include "demfem_mesh.h"
#include "demfem_partition.h"
#include "demfem_weighted_fe.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

namespace {
const char *STRESS_NAMES[2][6] = {{"sxx", "syy", "sxy"}, {"sxx", "syy", "szz", "sxy", "sxz", "syz"}};
// row-major 3x3 entries of each component (symmetric)
const int STRESS_IJ[2][6][2] = {{{0, 0}, {1, 1}, {0, 1}},
                                {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}}};
// largest out-of-balance force of the coupled reference, in mean contact forces, and relative
// mismatch of the packing's and the continuum's mean stress, without a warning
constexpr double BALANCE_WARN = 1.0;
constexpr double PRESTRESS_MISMATCH_WARN = 0.1;
}    // namespace

/* ----------------------------------------------------------------------
   body bx by [bz]  /  body_couple c | cx cy cz: numbers or v_name (equal-style)
------------------------------------------------------------------------- */

void FixDEMFEM::parse_body(int &iarg, int narg, char **arg)
{
  const bool couple = (strcmp(arg[iarg], "body_couple") == 0);
  const int nv = couple ? ndof - dim : dim, first = couple ? dim : 0;
  if (iarg + 1 + nv > narg)
    error->all(FLERR, "Fix demfem: {} needs {} values in {}d (numbers or v_name of equal-style "
               "variables)", arg[iarg], nv, dim);
  for (int k = 0; k < nv; k++) {
    const char *v = arg[iarg + 1 + k];
    const bool var = (strncmp(v, "v_", 2) == 0);
    if (!var && !utils::is_double(v))
      error->all(FLERR, "Fix demfem: {} needs {} values in {}d (numbers or v_name of equal-style "
                 "variables), not '{}'", arg[iarg], nv, dim, v);
    body_arg[first + k] = v;
    if (!var) body_val[first + k] = utils::numeric(FLERR, v, false, lmp);
  }
  have_body = 1;
  iarg += 1 + nv;
}

/* ----------------------------------------------------------------------
   prestress sxx syy sxy (2d) | sxx syy szz sxy sxz syz (3d): numbers or v_name
   prestress lithostatic K0 s0 [q]
   prestress particles [linear]
------------------------------------------------------------------------- */

void FixDEMFEM::parse_prestress(int &iarg, int narg, char **arg)
{
  if (prestress_mode != PRESTRESS_NONE) error->all(FLERR, "Fix demfem: prestress given twice");
  const int nc = (dim == 2) ? 3 : 6;
  const std::string usage = fmt::format(
      "prestress needs {} stress components {} (numbers or v_name of atom-style variables of x, "
      "y, z), or lithostatic K0 s0 [q], or particles [linear]", nc,
      dim == 2 ? "sxx syy sxy" : "sxx syy szz sxy sxz syz");
  if (iarg + 2 > narg) error->all(FLERR, "Fix demfem: {}", usage);
  const std::string form = arg[iarg + 1];
  if (form == "particles") {
    prestress_mode = PRESTRESS_PARTICLES;
    iarg += 2;
    if (iarg < narg && strcmp(arg[iarg], "linear") == 0) prestress_linear = 1, iarg++;
  } else if (form == "lithostatic") {
    if (iarg + 4 > narg) error->all(FLERR, "Fix demfem: prestress lithostatic needs K0 s0 [q]");
    litho_K0 = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
    litho_s0 = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
    iarg += 4;
    if (iarg < narg && utils::is_double(arg[iarg]))
      litho_q = utils::numeric(FLERR, arg[iarg++], false, lmp);
    if (!(litho_K0 >= 0.0) || !std::isfinite(litho_K0))
      error->all(FLERR, "Fix demfem: prestress lithostatic: K0 = {} must be >= 0", litho_K0);
    if (!std::isfinite(litho_s0) || !std::isfinite(litho_q))
      error->all(FLERR, "Fix demfem: prestress lithostatic: s0 and q must be finite");
    prestress_mode = PRESTRESS_LITHOSTATIC;
  } else {
    if (iarg + 1 + nc > narg)
      error->all(FLERR, "Fix demfem: {} (got {} values)", usage,
                 std::min(narg - iarg - 1, nc - 1));
    for (int k = 0; k < nc; k++) {
      const char *v = arg[iarg + 1 + k];
      if (strncmp(v, "v_", 2) == 0)
        prestress_var[k].var = v + 2;
      else if (utils::is_double(v))
        prestress_val[k] = utils::numeric(FLERR, v, false, lmp);
      else
        error->all(FLERR, "Fix demfem: prestress component {} = {} is neither a number nor "
                   "v_name; {}", STRESS_NAMES[dim - 2][k], v, usage);
    }
    prestress_mode = PRESTRESS_COMPONENTS;
    iarg += 1 + nc;
  }
}

/* ----------------------------------------------------------------------
   init: the fix gravity, the body-force variables, and where the fixes that
   add forces to the group stand
------------------------------------------------------------------------- */

void FixDEMFEM::init_body()
{
  int me_index = -1;
  for (int f = 0; f < modify->nfix; f++)
    if (modify->fix[f] == this) me_index = f;

  gravity_fix = nullptr;
  if (!gravity_id.empty()) {
    int ig = -1;
    for (int f = 0; f < modify->nfix; f++)
      if (gravity_id == modify->fix[f]->id) ig = f;
    if (ig < 0) error->all(FLERR, "Fix demfem: gravity fix {} does not exist", gravity_id);
    gravity_fix = modify->fix[ig];
    if (!utils::strmatch(gravity_fix->style, "^gravity"))
      error->all(FLERR, "Fix demfem: gravity fix {} is a fix {}, not a fix gravity", gravity_id,
                 gravity_fix->style);
    int gdim;
    if (!gravity_fix->extract("gvec", gdim))
      error->all(FLERR, "Fix demfem: fix gravity {} does not provide its acceleration",
                 gravity_id);
  }

  // a fix that adds forces after fix demfem's post_force is not seen by the coupling
  for (int f = me_index + 1; f < modify->nfix; f++) {
    Fix *other = modify->fix[f];
    if (!utils::strmatch(other->style, "^gravity") && !utils::strmatch(other->style, "^addforce") &&
        !utils::strmatch(other->style, "^aveforce"))
      continue;
    const int all = atoms_shared_with(other);
    if (all)
      error->all(FLERR, "Fix demfem {}: fix {} ({}) acts on {} atoms of group {} but is defined "
                 "after fix demfem, so its forces would miss the coupled equations of motion; "
                 "define it before fix demfem", id, other->id, other->style, all,
                 group->names[igroup]);
  }

  for (int k = 0; k < ndof; k++) {
    body_var[k] = -1;
    if (body_arg[k].compare(0, 2, "v_") != 0) continue;
    body_var[k] = input->variable->find(body_arg[k].c_str() + 2);
    if (body_var[k] < 0)
      error->all(FLERR, "Fix demfem: body variable {} does not exist", body_arg[k].substr(2));
    if (!input->variable->equalstyle(body_var[k]))
      error->all(FLERR, "Fix demfem: body variable {} is not equal-style", body_arg[k].substr(2));
  }
}

/* ----------------------------------------------------------------------
   the body loads of this step on the nodes: int (1 - w) N_a (rho g + b, k),
   which is the weighted lumped mass times (g + b/rho, k/(rho j))
------------------------------------------------------------------------- */

void FixDEMFEM::update_body_loads()
{
  if (!gravity_fix && !have_body) return;
  if (Fbody.size() != Vw.size()) Fbody.assign(Vw.size(), 0.0);
  if (gravity_fix) {
    int gdim;
    const double *g = (const double *) gravity_fix->extract("gvec", gdim);
    for (int d = 0; d < 3; d++) gvec[d] = g[d];
  }
  int any_var = 0;
  for (int k = 0; k < ndof; k++) any_var |= (body_var[k] >= 0);
  if (any_var) {
    modify->clearstep_compute();
    for (int k = 0; k < ndof; k++)
      if (body_var[k] >= 0) body_val[k] = input->variable->compute_equal(body_var[k]);
    modify->addstep_compute(update->ntimestep + 1);
  }
  // M_a g + V_a b: the weighted lumped mass and nodal volume (the density may vary), on the
  // owned nodes
  for (int l = 0; l < nowned; l++)
    for (int d = 0; d < ndof; d++) {
      const size_t o = (size_t) l * ndof + d;
      Fbody[o] = Vw[o] * body_val[d] + (d < dim ? Mw[o] * gvec[d] : 0.0);
    }
}

/* ----------------------------------------------------------------------
   the particles' share of gravity: fix gravity has added m g to every atom of
   its group; a group atom keeps w m g
------------------------------------------------------------------------- */

void FixDEMFEM::weight_gravity()
{
  if (!gravity_fix) return;
  double **f = atom->f;
  const double *rmass = atom->rmass;
  const int *mask = atom->mask;
  const int gbit = gravity_fix->groupbit;
  for (int i = 0; i < atom->nlocal; i++) {
    if (role[i] == ROLE_NONE || !(mask[i] & gbit)) continue;
    const double c = (1.0 - pa[i][PA_WEIGHT]) * rmass[i];
    if (c == 0.0) continue;
    for (int d = 0; d < dim; d++) f[i][d] -= c * gvec[d];
  }
}

/* ----------------------------------------------------------------------
   the potential of the gravity share the particles do not carry,
   + sum (1 - w) m g . q, which fix gravity's energy counts in full
------------------------------------------------------------------------- */

double FixDEMFEM::gravity_share_energy()
{
  if (!gravity_fix) return 0.0;
  double **x = atom->x;
  const imageint *image = atom->image;
  const double *rmass = atom->rmass;
  const int *mask = atom->mask;
  double e = 0.0;
  for (int i = 0; i < atom->nlocal; i++) {
    if (role[i] == ROLE_NONE || !(mask[i] & gravity_fix->groupbit)) continue;
    double xu[3];
    domain->unmap(x[i], image[i], xu);
    for (int d = 0; d < dim; d++)
      e += (1.0 - pa[i][PA_WEIGHT]) * rmass[i] * gvec[d] * (xu[d] - pa[i][PA_X + d]);
  }
  double all;
  MPI_Allreduce(&e, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

/* ----------------------------------------------------------------------
   F0 = int (1 - w) B^T sigma0 dV at the first setup after the roles are set
   (gravity and the pair forces of the reference are known by then)
------------------------------------------------------------------------- */

void FixDEMFEM::setup_prestress()
{
  F0.clear();    // (none: no initial stress)
  for (double &v : sigma0_covered) v = 0.0;
  if (prestress_mode == PRESTRESS_NONE) return;
  // sigma0 at the held elements' quadrature points
  const int ne = demfem_partition_num_elems(part), nq = lwfe ? demfem_wfe_num_qp(lwfe) : 0;
  const int32_t *elems = ne ? demfem_partition_elems(part) : nullptr;
  const double *xq = lwfe ? demfem_wfe_qp_coords(lwfe) : nullptr;
  std::vector<double> sig((size_t) ne * nq * 9 + 1, 0.0);
  tagint bad = MAXTAGINT;    // the first point whose stress fails (element * nq + point)
  std::string bad_msg;
  const int nc = (dim == 2) ? 3 : 6;

  double ghat[3] = {0, 0, 0}, gmag = 0.0;
  if (prestress_mode == PRESTRESS_PARTICLES) {
    if (!sigma_measured_set && restart_nodal)
      error->all(FLERR, "Fix demfem {}: prestress particles: the restart file holds no measured "
                 "prestress (it was written by a fix demfem without prestress particles), and "
                 "the packing it was measured on is no longer the current one", id);
    if (!sigma_measured_set) {
      // (the balance report's measurement of the same packing too)
      PackingFigures &pk = reference_packing;
      if (!packing_stress(sigma_measured, pk.vol, pk.ncontact, pk.scatter,
                          prestress_linear ? sigma_measured + 9 : nullptr))
        error->all(FLERR, "Fix demfem: prestress particles: {}", pk.vol == 0.0 ?
                   "no element lies wholly in the particle domain or the overlap region, where "
                   "the packing is measured" : "no contact between particles of the group in "
                   "the elements under the particles (is the packing prestressed?)");
      sigma_measured_set = 1;
      std::copy_n(sigma_measured, 9, pk.sigma);
      pk.measured = true;
      const double *m = sigma_measured;
      if (comm->me == 0)
        utils::logmesg(lmp, "Fix demfem {}: prestress measured from {} contacts in the covered "
                       "elements (volume {:.6g}): sxx {:.6g} syy {:.6g} szz {:.6g} sxy {:.6g} "
                       "sxz {:.6g} syz {:.6g}; element means scatter about it by {:.3g} (rms, "
                       "relative)\n", id, (bigint) pk.ncontact, pk.vol, m[0], m[4], m[8], m[1],
                       m[2], m[5], pk.scatter);
      if (prestress_linear && comm->me == 0)
        utils::logmesg(lmp, "Fix demfem {}: prestress particles linear: the mean at ({:.6g}, "
                       "{:.6g}, {:.6g}), applied gradients d/dx d/dy d/dz: {}\n", id, m[36], m[37],
                       m[38], gradient_text(m + 9));
    }
  } else if (prestress_mode == PRESTRESS_LITHOSTATIC) {
    if (!gravity_fix)
      error->all(FLERR, "Fix demfem: prestress lithostatic needs the gravity keyword (the fix "
                 "gravity that gives its direction and magnitude)");
    gmag = sqrt(gvec[0] * gvec[0] + gvec[1] * gvec[1] + gvec[2] * gvec[2]);
    if (gmag == 0.0)
      error->all(FLERR, "Fix demfem: prestress lithostatic: the acceleration of fix gravity {} is "
                 "zero at the first run", gravity_id);
    for (int d = 0; d < 3; d++) ghat[d] = gvec[d] / gmag;
    if (std::isnan(uniform_rho))
      error->all(FLERR, "Fix demfem: prestress lithostatic needs one density rho over the mesh, "
                 "but the materials give the elements different densities; write the "
                 "lithostatic profile as prestress components (variables of x, y, z)");
  } else {
    for (int k = 0; k < nc; k++)
      if (!prestress_var[k].var.empty())
        setup_ref_formula(prestress_var[k], fmt::format("prestress {}", STRESS_NAMES[dim - 2][k]),
                          STRESS_NAMES[dim - 2][k]);
  }

  for (int e = 0; e < ne; e++) {
    for (int q = 0; q < nq; q++) {
      const size_t p = (size_t) e * nq + q;
      const tagint key = (tagint) elems[e] * nq + q;
      double X[3] = {xq[p * dim], xq[p * dim + 1], dim == 3 ? xq[p * dim + 2] : 0.0};
      double *s = &sig[p * 9];
      if (prestress_mode == PRESTRESS_PARTICLES) {
        // the mean, plus the gradient times the distance from the fitted region's center
        const double *gr = sigma_measured + 9, *c = sigma_measured + 36;
        for (int k = 0; k < 9; k++)
          s[k] = sigma_measured[k] + gr[3 * k] * (X[0] - c[0]) + gr[3 * k + 1] * (X[1] - c[1]) +
                 gr[3 * k + 2] * (X[2] - c[2]);
        // an unbonded packing carries no tension: where the extrapolated field's mean stress
        // is tensile (above the surface of a bed under gravity) the initial stress is zero
        if (s[0] + s[4] + s[8] > 0.0) std::fill(s, s + 9, 0.0);
      } else if (prestress_mode == PRESTRESS_LITHOSTATIC) {
        // depth below the surface plane -ghat.X = s0; above it (the top of a rough bed that
        // the mesh covers) the material is unloaded: no stress, not even the surcharge
        const double depth = litho_s0 + ghat[0] * X[0] + ghat[1] * X[1] + ghat[2] * X[2];
        const double sv = (depth < 0.0) ? 0.0 : -(litho_q + uniform_rho * gmag * depth);
        for (int a = 0; a < 3; a++)
          for (int b = 0; b < 3; b++)
            s[3 * a + b] = sv * (litho_K0 * (a == b) + (1.0 - litho_K0) * ghat[a] * ghat[b]);
      } else {
        for (int k = 0; k < nc; k++) {
          double v;
          if (prestress_var[k].var.empty()) {
            v = prestress_val[k];
          } else {
            std::string why;
            v = eval_ref_formula(prestress_var[k], X, &why);
            if (!why.empty() && key < bad)
              bad = key, bad_msg = fmt::format("Fix demfem: prestress variable {} cannot be "
                                               "evaluated at quadrature point {} of element {}, "
                                               "reference point ({}, {}, {}): {}",
                                               prestress_var[k].var, q, elems[e], X[0], X[1],
                                               X[2], why);
          }
          if (!std::isfinite(v) && key < bad)
            bad = key, bad_msg = fmt::format("Fix demfem: prestress {} is {} at quadrature point "
                                             "{} of element {}, reference point ({}, {}, {}); a "
                                             "stress must be finite", STRESS_NAMES[dim - 2][k], v,
                                             q, elems[e], X[0], X[1], X[2]);
          const int a = STRESS_IJ[dim - 2][k][0], b = STRESS_IJ[dim - 2][k][1];
          s[3 * a + b] = s[3 * b + a] = v;
        }
      }
    }
  }
  error_at_min_tag(FLERR, bad, bad_msg);
  demfem_error err;
  std::vector<double> f0l(Floc.size(), 0.0);
  if (lwfe && demfem_wfe_prestress_force(lwfe, sig.data(), f0l.data(), &err))
    error->one(FLERR, "Fix demfem: prestress: {}", err.message);
  F0.assign(f0l.begin(), f0l.begin() + (size_t) nowned * ndof);    // (the owned nodes' rows)

  // its mean over the covered elements, for the comparison with the packing (report_balance)
  const std::vector<char> covered = covered_elements();
  const std::vector<double> ve = element_volumes();
  const unsigned char *counted = ne ? demfem_partition_elem_counted(part) : nullptr;
  double mine[10] = {0.0}, all[10];    // the volume, then the integral of sigma0
  for (int e = 0; e < ne; e++) {
    if (!covered[e] || !counted[e]) continue;
    mine[0] += ve[e];
    for (int q = 0; q < nq; q++)
      for (int k = 0; k < 9; k++) mine[1 + k] += ve[e] / nq * sig[((size_t) e * nq + q) * 9 + k];
  }
  MPI_Allreduce(mine, all, 10, MPI_DOUBLE, MPI_SUM, world);
  for (int k = 0; k < 9; k++) sigma0_covered[k] = (all[0] > 0.0) ? all[1 + k] / all[0] : 0.0;
}

/* ----------------------------------------------------------------------
   of the held elements (in their local numbering): those wholly in the
   particle domain or the overlap region, where the packing fills the
   element ("covered")
------------------------------------------------------------------------- */

std::vector<char> FixDEMFEM::covered_elements() const
{
  const int ne = demfem_partition_num_elems(part);
  std::vector<char> covered(ne, 1);
  if (!ne) return covered;
  const int32_t *conn = demfem_mesh_connectivity(lmesh);
  for (int e = 0; e < ne; e++)
    for (int a = 0; a < npe; a++) {
      const int l = conn[(size_t) e * npe + a];    // (a local node: its stored row)
      const double *Y = &row_X[(size_t) l * dim];
      double Ya[3] = {Y[0], Y[1], dim == 3 ? Y[2] : 0.0};
      const int inP = particles_id.empty() ? (row_w[l] > 0.0) : region_match(particles_id, Ya);
      if (!inP && region_match(overlap_id, Ya) != 1) covered[e] = 0;
    }
  return covered;
}

/* ----------------------------------------------------------------------
   the mean stress of the packing now, sigma = -1/V sum_c r_c (x) F_c
   (r = x_i - x_j, F on i), over the contacts between atoms of the group whose
   midpoint lies in a covered element, V = the covered volume; symmetrised.
   Also the rms scatter of the element means about it (relative, Frobenius)
   and the number of contacts.  With grad (27 + 3 values): the linear field
   sigma(X) = sigma + grad (X - Xc) whose first moments over the covered
   region equal the contacts' (int X_d sigma dV = sum_c X_d,c s_c, X_c the
   contact's reference midpoint), Xc the region's centroid, so that a depth
   gradient (gravity) is measured with the mean.  False if no element is
   covered or no contact counted.  Collective.
------------------------------------------------------------------------- */

bool FixDEMFEM::packing_stress(double *sigma, double &vol, double &ncontact, double &scatter,
                               double *grad)
{
  auto pair = dynamic_cast<PairDEMFEMGranular *>(force->pair_match("demfem/granular", 1));
  const int *mask = atom->mask;
  double **x = atom->x;
  // the contacts' reference midpoints M, branch vectors and forces, then their elements
  std::vector<double> Ms, dF;
  pair->for_each_contact([&](int i, int j, const double *F) {
    if (!(mask[i] & groupbit) || !(mask[j] & groupbit)) return;
    double del[3] = {x[i][0] - x[j][0], x[i][1] - x[j][1], x[i][2] - x[j][2]};
    double M[3];
    reference_in_box(i, M);
    for (int d = 0; d < 3; d++) M[d] -= 0.5 * del[d];
    if (dim == 2) M[2] = 0.0;
    wrap_into_box(M);    // the midpoint of a contact through a periodic boundary
    Ms.insert(Ms.end(), M, M + 3);
    dF.insert(dF.end(), {del[0], del[1], del[2], F[0], F[1], F[2]});
  });
  const std::vector<Located> at = locate_points(Ms);
  release_locator();
  // each contact to the rank that counts its element: element, M, branch vector, force
  std::vector<std::vector<double>> to(comm->nprocs);
  for (size_t c = 0; c < at.size(); c++) {
    if (at[c].elem < 0) continue;
    std::vector<double> &b = to[at[c].counter];
    b.push_back(at[c].elem);
    b.insert(b.end(), &Ms[3 * c], &Ms[3 * c + 3]);
    b.insert(b.end(), &dF[6 * c], &dF[6 * c + 6]);
  }
  const std::vector<std::vector<double>> got = exchange_all(to);

  // per counted covered element: 9 sums; over them all: the volume, the 9 sums, the first
  // moments sum_c X_d s_c [9][3], the count
  const int ne = demfem_partition_num_elems(part);
  const unsigned char *counted = ne ? demfem_partition_elem_counted(part) : nullptr;
  const std::vector<char> covered = covered_elements();
  const std::vector<double> ve = element_volumes();
  std::vector<double> S((size_t) ne * 9 + 1, 0.0);
  double tot[38] = {0.0}, all[38];    // volume, sums [9], moments [27], count
  double *T1 = tot + 10;
  for (const auto &from : got)
    for (size_t k = 0; k < from.size(); k += 10) {
      const int e = demfem_partition_elem_index(part, (int32_t) from[k]);    // (held: counted)
      if (!covered[e]) continue;
      const double *M = &from[k + 1], *del = M + 3, *F = del + 3;
      for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
          S[(size_t) e * 9 + 3 * a + b] -= del[a] * F[b];
          for (int d = 0; d < 3; d++) T1[(3 * a + b) * 3 + d] -= del[a] * F[b] * M[d];
        }
      tot[37] += 1.0;
    }
  for (int e = 0; e < ne; e++) {
    if (!covered[e] || !counted[e]) continue;
    tot[0] += ve[e];
    for (int k = 0; k < 9; k++) tot[1 + k] += S[(size_t) e * 9 + k];
  }
  MPI_Allreduce(tot, all, 38, MPI_DOUBLE, MPI_SUM, world);
  vol = all[0];
  const double *sum = all + 1;
  ncontact = all[37];
  if (vol == 0.0 || ncontact == 0.0) return false;
  for (int k = 0; k < 9; k++) sigma[k] = 0.0;
  for (int a = 0; a < dim; a++)
    for (int b = 0; b < dim; b++) sigma[3 * a + b] = 0.5 * (sum[3 * a + b] + sum[3 * b + a]) / vol;

  double norm = 0.0, dev = 0.0, dev_all;
  for (int k = 0; k < 9; k++) norm += sigma[k] * sigma[k];
  for (int e = 0; e < ne; e++) {
    if (!covered[e] || !counted[e]) continue;
    for (int a = 0; a < dim; a++)
      for (int b = 0; b < dim; b++) {
        const double *Se = &S[(size_t) e * 9];
        const double se = 0.5 * (Se[3 * a + b] + Se[3 * b + a]) / ve[e];
        dev += (se - sigma[3 * a + b]) * (se - sigma[3 * a + b]) * ve[e];
      }
  }
  MPI_Allreduce(&dev, &dev_all, 1, MPI_DOUBLE, MPI_SUM, world);
  scatter = (norm > 0.0) ? sqrt(dev_all / vol / norm) : 0.0;
  if (grad && std::isnan(uniform_rho))
    error->all(FLERR, "Fix demfem: prestress particles linear needs one density rho over the mesh "
               "(its gradient is made to balance rho g)");
  if (grad && !linear_stress_fit(sum, all + 10, covered, grad))
    error->all(FLERR, "Fix demfem: prestress particles linear: the covered elements do not span "
               "the {} directions, so no gradient can be fitted", dim);
  return true;
}

/* ----------------------------------------------------------------------
   the gradient of the linear stress field with the contacts' first moments
   over the covered region: J grad_k = sum_c s_c,k (X_c - Xc), with
   Xc = int X dV / V and J = int (X - Xc)(X - Xc)^T dV (exact element
   integrals from the consistent mass of a unit density); T0 the sums of s_c,
   T1 their first moments.  grad [9][3] then the center [3]; symmetrised.
------------------------------------------------------------------------- */

bool FixDEMFEM::linear_stress_fit(const double *T0, const double *T1,
                                  const std::vector<char> &covered, double *grad) const
{
  // the covered region's volume and moments, over the held elements each rank counts
  const int ne = demfem_partition_num_elems(part);
  const unsigned char *counted = ne ? demfem_partition_elem_counted(part) : nullptr;
  const int32_t *conn = ne ? demfem_mesh_connectivity(lmesh) : nullptr;
  const double *Y = ne ? demfem_mesh_coords(lmesh) : nullptr;
  const auto type = (demfem_elem_type) mesh_type;
  double mine[13] = {0.0}, all[13];    // V, m1 [3], m2 [3][3]
  double &Vm = mine[0], *m1m = mine + 1, *m2m = mine + 4;
  for (int e = 0; e < ne; e++) {
    if (!covered[e] || !counted[e]) continue;
    double xe[DEMFEM_MAX_NPE * 3], ml[DEMFEM_MAX_NPE], mc[DEMFEM_MAX_NPE * DEMFEM_MAX_NPE];
    for (int a = 0; a < npe; a++)
      for (int d = 0; d < dim; d++) xe[a * dim + d] = Y[conn[(size_t) e * npe + a] * dim + d];
    demfem_elem_mass(type, xe, ml, mc, nullptr);
    for (int a = 0; a < npe; a++) {
      Vm += ml[a];
      for (int i = 0; i < dim; i++) {
        m1m[i] += ml[a] * xe[a * dim + i];
        for (int b = 0; b < npe; b++)
          for (int j = 0; j < dim; j++)
            m2m[3 * i + j] += mc[a * npe + b] * xe[a * dim + i] * xe[b * dim + j];
      }
    }
  }
  MPI_Allreduce(mine, all, 13, MPI_DOUBLE, MPI_SUM, world);
  const double V = all[0], *m1 = all + 1;
  double m2[3][3];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) m2[i][j] = all[4 + 3 * i + j];
  double c[3] = {0, 0, 0}, J[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 1}};
  for (int i = 0; i < dim; i++) c[i] = m1[i] / V;
  for (int i = 0; i < dim; i++)
    for (int j = 0; j < dim; j++) J[i][j] = m2[i][j] - V * c[i] * c[j];
  // J^-1 by cofactors (3 x 3; in 2d the third row and column are the identity)
  const double det = J[0][0] * (J[1][1] * J[2][2] - J[1][2] * J[2][1]) -
                     J[0][1] * (J[1][0] * J[2][2] - J[1][2] * J[2][0]) +
                     J[0][2] * (J[1][0] * J[2][1] - J[1][1] * J[2][0]);
  double scale = 0.0;
  for (int i = 0; i < dim; i++) scale = std::max(scale, J[i][i]);
  if (!(fabs(det) > 1e-12 * pow(scale, dim == 2 ? 2 : 3))) return false;
  double Ji[3][3];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      const int i1 = (j + 1) % 3, i2 = (j + 2) % 3, j1 = (i + 1) % 3, j2 = (i + 2) % 3;
      Ji[i][j] = (J[i1][j1] * J[i2][j2] - J[i1][j2] * J[i2][j1]) / det;
    }
  double g[9][3];
  for (int k = 0; k < 9; k++) {
    double t[3] = {0, 0, 0};
    for (int d = 0; d < dim; d++) t[d] = T1[3 * k + d] - c[d] * T0[k];
    for (int i = 0; i < 3; i++) g[k][i] = (i < dim) ? Ji[i][0] * t[0] + Ji[i][1] * t[1] + Ji[i][2] * t[2] : 0.0;
  }
  for (int k = 0; k < 27; k++) grad[k] = 0.0;
  for (int a = 0; a < dim; a++)
    for (int b = 0; b < dim; b++)
      for (int i = 0; i < dim; i++) grad[(3 * a + b) * 3 + i] = 0.5 * (g[3 * a + b][i] + g[3 * b + a][i]);
  for (int i = 0; i < 3; i++) grad[27 + i] = c[i];
  if (comm->me == 0) {
    // the packing's own gradient, and its divergence against the continuum's body force
    double div[3] = {0, 0, 0}, f[3] = {0, 0, 0};
    for (int a = 0; a < dim; a++) {
      for (int b = 0; b < dim; b++) div[a] += grad[(3 * a + b) * 3 + b];
      f[a] = -(uniform_rho * gvec[a] + body_val[a]);
    }
    utils::logmesg(lmp, "Fix demfem {}: prestress particles linear: the packing's gradients "
                   "d/dx d/dy d/dz: {}; div sigma ({:.6g}, {:.6g}, {:.6g}) against -(rho g + b) = "
                   "({:.6g}, {:.6g}, {:.6g}), which the applied gradients below satisfy\n", id,
                   gradient_text(grad), div[0], div[1], div[2], f[0], f[1], f[2]);
  }
  return equilibrate_gradient(grad, J);
}

// "sxx a b c, syy ..., sxy ..." of a gradient [9][3]
std::string FixDEMFEM::gradient_text(const double *gr) const
{
  std::string text;
  const int nc = (dim == 2) ? 3 : 6;
  for (int k = 0; k < nc; k++) {
    const int a = STRESS_IJ[dim - 2][k][0], b = STRESS_IJ[dim - 2][k][1];
    const double *g = gr + (3 * a + b) * 3;
    text += fmt::format("{}{} {:.6g} {:.6g} {:.6g}", k ? ", " : "", STRESS_NAMES[dim - 2][k], g[0],
                        g[1], g[2]);
  }
  return text;
}

/* ----------------------------------------------------------------------
   the fitted gradient made the nearest (in the fit's norm, J-weighted) that
   balances the body force of the continuum, div sigma0 + rho g + b = 0 (a
   linear field has a constant divergence): the statistical error of a
   finite packing's gradient would otherwise leave the continuum out of
   balance wherever w = 0.  A small KKT system: unknowns the gradients of
   the symmetric components, dim constraints.  False if singular.
------------------------------------------------------------------------- */

bool FixDEMFEM::equilibrate_gradient(double *grad, const double J[3][3]) const
{
  const int nc = (dim == 2) ? 3 : 6, nu = nc * dim, n = nu + dim;
  double f[3] = {0, 0, 0};
  for (int d = 0; d < dim; d++) f[d] = uniform_rho * gvec[d] + body_val[d];
  std::vector<double> K((size_t) n * n, 0.0), r(n, 0.0);
  for (int k = 0; k < nc; k++) {
    const int a = STRESS_IJ[dim - 2][k][0], b = STRESS_IJ[dim - 2][k][1];
    const double wk = (a == b) ? 1.0 : 2.0;    // an off-diagonal component counts twice
    for (int i = 0; i < dim; i++) {
      for (int j = 0; j < dim; j++) {
        K[(size_t) (k * dim + i) * n + k * dim + j] = wk * J[i][j];
        r[k * dim + i] += wk * J[i][j] * grad[(3 * a + b) * 3 + j];
      }
    }
    // constraint rows: row a gets d sigma_ab / d x_b, row b (if b != a) d sigma_ba / d x_a
    K[(size_t) (nu + a) * n + k * dim + b] += 1.0;
    if (a != b) K[(size_t) (nu + b) * n + k * dim + a] += 1.0;
  }
  for (int c = 0; c < dim; c++) {
    for (int u = 0; u < nu; u++) K[(size_t) u * n + nu + c] = K[(size_t) (nu + c) * n + u];
    r[nu + c] = -f[c];
  }
  // Gaussian elimination with partial pivoting
  for (int col = 0; col < n; col++) {
    int piv = col;
    for (int row = col + 1; row < n; row++)
      if (fabs(K[(size_t) row * n + col]) > fabs(K[(size_t) piv * n + col])) piv = row;
    if (K[(size_t) piv * n + col] == 0.0) return false;
    if (piv != col) {
      for (int j = 0; j < n; j++) std::swap(K[(size_t) piv * n + j], K[(size_t) col * n + j]);
      std::swap(r[piv], r[col]);
    }
    for (int row = col + 1; row < n; row++) {
      const double m = K[(size_t) row * n + col] / K[(size_t) col * n + col];
      for (int j = col; j < n; j++) K[(size_t) row * n + j] -= m * K[(size_t) col * n + j];
      r[row] -= m * r[col];
    }
  }
  for (int row = n - 1; row >= 0; row--) {
    for (int j = row + 1; j < n; j++) r[row] -= K[(size_t) row * n + j] * r[j];
    r[row] /= K[(size_t) row * n + row];
  }
  for (int k = 0; k < nc; k++) {
    const int a = STRESS_IJ[dim - 2][k][0], b = STRESS_IJ[dim - 2][k][1];
    for (int i = 0; i < dim; i++) grad[(3 * a + b) * 3 + i] = grad[(3 * b + a) * 3 + i] = r[k * dim + i];
  }
  return true;
}

// the volume (2d: area) of every held element (local numbering)
std::vector<double> FixDEMFEM::element_volumes() const
{
  const int ne = demfem_partition_num_elems(part);
  std::vector<double> ve(ne, 0.0);
  if (!ne) return ve;
  const int32_t *conn = demfem_mesh_connectivity(lmesh);
  const double *Y = demfem_mesh_coords(lmesh);
  const auto type = (demfem_elem_type) mesh_type;
  for (int e = 0; e < ne; e++) {
    double xe[DEMFEM_MAX_NPE * 3], ml[DEMFEM_MAX_NPE];
    for (int a = 0; a < npe; a++)
      for (int d = 0; d < dim; d++) xe[a * dim + d] = Y[conn[(size_t) e * npe + a] * dim + d];
    demfem_elem_mass(type, xe, ml, nullptr, nullptr);    // the mesh has valid Jacobians
    for (int a = 0; a < npe; a++) ve[e] += ml[a];
  }
  return ve;
}

/* ----------------------------------------------------------------------
   the continuum alone: where w = 0 on a whole element patch, the initial
   stress must balance the body loads and tractions, or the continuum
   drifts away from its reference.  Residual F_ext + F_body - F0 on the free
   DOFs of those nodes, warned about when above 1e-3 of the largest of them.
------------------------------------------------------------------------- */

void FixDEMFEM::check_prestress_balance()
{
  if (prestress_mode == PRESTRESS_NONE) return;
  // the local nodes whose elements all have w = 0 at every node (complete for the owned nodes:
  // their rank holds every element around them)
  const int ne = demfem_partition_num_elems(part);
  const int32_t *conn = ne ? demfem_mesh_connectivity(lmesh) : nullptr;
  std::vector<char> pure(lnode.size() + 1, 1);
  for (int e = 0; e < ne; e++) {
    int all0 = 1;
    for (int a = 0; a < npe; a++) all0 &= (row_w[conn[(size_t) e * npe + a]] == 0.0);
    if (!all0)
      for (int a = 0; a < npe; a++) pure[conn[(size_t) e * npe + a]] = 0;
  }
  // over the owned nodes, then the ranks: the scale, and the worst residual with its node (the
  // lowest-numbered of equal ones)
  double scale = 0.0;
  struct {
    double r;
    int node;
  } worst = {0.0, nn}, all;
  for (int l = 0; l < nowned; l++)
    for (int d = 0; d < ndof; d++) {
      const size_t o = (size_t) l * ndof + d;
      const double fb = Fbody.empty() ? 0.0 : Fbody[o];
      scale = std::max({scale, std::fabs(F0[o]), std::fabs(fb), std::fabs(Fext[o])});
      if (!pure[l] || row_role[l] != DEMFEM_NODE_FREE || row_hold[o] != HOLD_NONE) continue;
      const double r = std::fabs(Fext[o] + fb - F0[o]);
      if (r > worst.r) worst = {r, lnode[l]};
    }
  double scale_all;
  MPI_Allreduce(&scale, &scale_all, 1, MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(&worst, &all, 1, MPI_DOUBLE_INT, MPI_MAXLOC, world);
  if (!(all.r > 0.0 && all.r > 1e-3 * scale_all)) return;
  // the worst node's reference position, from its owner
  const int w = all.node, r = stored_row(w);
  double Y[3] = {0.0, 0.0, 0.0}, Yall[3];
  if (r >= 0 && r < nowned) std::copy_n(&row_X[(size_t) r * dim], dim, Y);
  MPI_Allreduce(Y, Yall, 3, MPI_DOUBLE, MPI_SUM, world);
  if (comm->me == 0)
    error->warning(FLERR, "Fix demfem {}: the initial stress does not balance the body force and "
                   "loads of the continuum: at free node {} ({}, {}{}) the residual is {:.3g} of "
                   "the largest nodal load; the continuum will move away from its reference. "
                   "Check rho, the gravity, the prestress gradient, and the tractions "
                   "sigma0.n on free boundaries", id, w, Yall[0], Yall[1],
                   dim == 3 ? fmt::format(", {}", Yall[2]) : "", all.r / scale_all);
}

/* ----------------------------------------------------------------------
   the first setup after the roles are set: how far the coupled reference is
   from equilibrium.  (1) The largest acceleration of a free DOF times the
   mean particle mass, in mean contact forces (unweighted, of the group's
   contacts): particles (fit and free) and free nodes (translations).  In a
   random packing this is at least the element-scale noise of the discrete
   forces against a smooth continuum (about 0.2 in examples/coupled-prestress),
   so only a gross imbalance is warned about.  (2) The systematic part: the
   packing's mean stress in the covered elements against the continuum's
   initial stress there (not after a restart, where the packing has moved).
------------------------------------------------------------------------- */

void FixDEMFEM::report_balance()
{
  const PackingFigures &pk = reference_packing;
  double mass = 0.0;    // the particles'
  double amax = 0.0;
  tagint worst = MAXTAGINT;
  int nparticles = 0;
  for (int i = 0; i < atom->nlocal; i++) {
    if (role[i] == ROLE_NONE) continue;
    mass += atom->rmass[i];
    nparticles++;
    if (role[i] == ROLE_GHOST) continue;
    const double *f = atom->f[i];
    const double a = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]) / atom->rmass[i];
    if (a > amax || (a == amax && atom->tag[i] < worst)) amax = a, worst = atom->tag[i];
  }
  double mass_all, amax_all;
  int np_all;
  MPI_Allreduce(&mass, &mass_all, 1, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&nparticles, &np_all, 1, MPI_INT, MPI_SUM, world);
  MPI_Allreduce(&amax, &amax_all, 1, MPI_DOUBLE, MPI_MAX, world);
  tagint mine = (amax == amax_all) ? worst : MAXTAGINT, worst_all;
  MPI_Allreduce(&mine, &worst_all, 1, MPI_LMP_TAGINT, MPI_MIN, world);
  if (pk.contacts == 0.0 || pk.force_sum == 0.0) {
    if (comm->me == 0)
      utils::logmesg(lmp, "Fix demfem {}: reference state: no contact forces between particles "
                     "of group {} (a stress-free reference)\n", id, group->names[igroup]);
    return;
  }

  // the free nodes over their owners (the lowest-numbered of equal ones)
  struct {
    double a;
    int node;
  } wnode = {0.0, -1}, wnode_all;
  for (int l = 0; l < nowned; l++) {
    if (row_role[l] != DEMFEM_NODE_FREE) continue;
    double an = 0.0;
    for (int c = 0; c < dim; c++)
      if (row_hold[(size_t) l * ndof + c] == HOLD_NONE)
        an += A[(size_t) l * ndof + c] * A[(size_t) l * ndof + c];
    if (sqrt(an) > wnode.a) wnode = {sqrt(an), lnode[l]};
  }
  MPI_Allreduce(&wnode, &wnode_all, 1, MPI_DOUBLE_INT, MPI_MAXLOC, world);
  const int worst_node = wnode_all.node;
  const double fmean = pk.force_sum / pk.contacts, mmean = mass_all / np_all;
  const double rp = amax_all * mmean / fmean, rn = wnode_all.a * mmean / fmean;

  const bool measured = pk.measured;
  const double *sp = pk.sigma;
  double mismatch = -1.0;
  if (measured) {
    double d2 = 0.0, n2 = 0.0;
    for (int k = 0; k < 9; k++) {
      d2 += (sigma0_covered[k] - sp[k]) * (sigma0_covered[k] - sp[k]);
      n2 += sp[k] * sp[k];
    }
    mismatch = (n2 > 0.0) ? sqrt(d2 / n2) : 0.0;
  }
  if (comm->me != 0) return;
  utils::logmesg(lmp, "Fix demfem {}: balance of the coupled reference: mean contact force "
                 "{:.6g} ({} contacts); largest out-of-balance force (acceleration times the "
                 "mean particle mass) {:.3g} mean contact forces at a particle (atom {}), {:.3g} "
                 "at a node (node {})\n", id, fmean, (bigint) pk.contacts, rp, worst_all, rn,
                 worst_node);
  if (measured) {
    const double *c = sigma0_covered;
    utils::logmesg(lmp, "Fix demfem {}: mean stress in the covered elements: packing sxx {:.6g} "
                   "syy {:.6g} szz {:.6g} sxy {:.6g} sxz {:.6g} syz {:.6g}, continuum prestress "
                   "sxx {:.6g} syy {:.6g} szz {:.6g} sxy {:.6g} sxz {:.6g} syz {:.6g}: they "
                   "differ by {:.3g} (relative)\n", id, sp[0], sp[4], sp[8], sp[1], sp[2], sp[5],
                   c[0], c[4], c[8], c[1], c[2], c[5], mismatch);
    if (mismatch > PRESTRESS_MISMATCH_WARN)
      error->warning(FLERR, "Fix demfem {}: the packing carries a mean stress that the "
                     "continuum's initial stress does not match (they differ by {:.3g} in the "
                     "covered elements): the two will strain each other until they balance; "
                     "give the continuum the packing's stress (prestress particles, or "
                     "lithostatic, or components) and far-boundary tractions or bcs that hold "
                     "it", id, mismatch);
  }
  if (rp > BALANCE_WARN || rn > BALANCE_WARN)
    error->warning(FLERR, "Fix demfem {}: the coupled reference state is out of balance by {:.3g} "
                   "mean contact forces ({}): check the prestress, gravity on both descriptions "
                   "(gravity keyword) and the far-boundary tractions or bcs", id,
                   std::max(rp, rn), rp >= rn ? fmt::format("atom {}", worst_all) :
                   fmt::format("node {}", worst_node));
}

/* ----------------------------------------------------------------------
   at the first setup after the roles are set (gravity, the variables and the
   pair forces of the reference are known by then): the body loads, F0, the
   check of the continuum's own balance, and the packing's stress for
   report_balance (not after a restart, where the packing has moved; the
   pair forces do not change within the setup)
------------------------------------------------------------------------- */

void FixDEMFEM::setup_reference()
{
  if (!balance_pending) return;
  PackingFigures &pk = reference_packing;
  pk.measured = false;    // (setup_prestress measures the packing for prestress particles)
  update_body_loads();
  setup_prestress();
  check_prestress_balance();
  auto pair = dynamic_cast<PairDEMFEMGranular *>(force->pair_match("demfem/granular", 1));
  const int *mask = atom->mask;
  double s[2] = {0.0, 0.0}, sall[2];
  pair->for_each_contact([&](int i, int j, const double *F) {
    if (!(mask[i] & groupbit) || !(mask[j] & groupbit)) return;
    s[0] += sqrt(F[0] * F[0] + F[1] * F[1] + F[2] * F[2]);
    s[1] += 1.0;
  });
  MPI_Allreduce(s, sall, 2, MPI_DOUBLE, MPI_SUM, world);
  pk.force_sum = sall[0];
  pk.contacts = sall[1];
  if (!pk.measured)
    pk.measured = !restart_nodal && sall[0] > 0.0 && sall[1] > 0.0 &&
                  packing_stress(pk.sigma, pk.vol, pk.ncontact, pk.scatter);
}
