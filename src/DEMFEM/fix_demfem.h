/* -*- c++ -*- ----------------------------------------------------------
   DEMFEM package for LAMMPS: fix demfem.
   Couples the DEM particles of the fix group to a linear micropolar FE
   mesh through an overlap region (Regueiro, IMECE2007-42717; design note
   FORMULATION.md).  A thin adapter over libdemfem (src/DEMFEM/core): it
   parses the input, moves data between LAMMPS and the libdemfem arrays,
   does the MPI reductions, and integrates free particles and free nodes
   with velocity Verlet.  See doc/src/fix_demfem.rst.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(demfem,FixDEMFEM);
// clang-format on
#else

#ifndef LMP_FIX_DEMFEM_H
#define LMP_FIX_DEMFEM_H

#include "fix.h"

#include <string>
#include <vector>

struct demfem_mesh;
struct demfem_fe;
struct demfem_wfe;
struct demfem_locator;
struct demfem_coupling;

namespace LAMMPS_NS {

class FixDEMFEM : public Fix {
 public:
  FixDEMFEM(class LAMMPS *, int, char **);
  ~FixDEMFEM() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void initial_integrate(int) override;
  void post_force(int) override;
  void final_integrate() override;
  void end_of_step() override;
  void reset_dt() override;

  // minimize (FORMULATION 8): the free FE nodal DOFs are extra global minimizer DOFs
  void setup_pre_force(int) override;
  void min_setup(int) override;
  void min_pre_force(int) override;
  void min_post_force(int) override;
  double min_energy(double *) override;
  void min_store() override;
  void min_step(double, double *) override;
  double max_alpha(double *) override;
  int min_dof() override;

  double compute_scalar() override;
  double compute_vector(int) override;
  double compute_array(int, int) override;
  int modify_param(int, char **) override;
  void *extract(const char *, int &) override;

  void write_restart(FILE *) override;
  void restart(char *) override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  double memory_usage() override;

  // per-atom columns (also the per-atom output array)
  enum {
    PA_ROLE = 0, PA_WEIGHT, PA_THETA, PA_X = PA_THETA + 3, PA_SLOT = PA_X + 3,
    PA_GF,    // generalized force (B^T f_y) on the particle's DOFs: force[3], torque[3]
    PA_NCOL = PA_GF + 6
  };
  enum { ROLE_NONE = -1, ROLE_FREE = 0, ROLE_FIT = 1, ROLE_GHOST = 2 };

 protected:
  int dim, ndof, npe;
  double dtv, dtf;
  double inertia_factor;    // I = inertia_factor m r^2
  double damp;              // mass-proportional damping a [1/time]
  int mass_option;          // DEMFEM_MASS_CONSISTENT / LUMPED
  int quad_order;

  // mesh and models (replicated on every rank)
  demfem_mesh *mesh;
  demfem_fe *fe;
  demfem_wfe *wfe;
  demfem_locator *loc;
  demfem_coupling *cpl;
  double mat[8];    // lambda mu kappa alpha beta gamma rho j
  int nn;

  // regions and weight profile
  std::string overlap_id, particles_id;
  int wprofile;    // DEMFEM_WEIGHT_STEP/LINEAR/CUBIC, or WEIGHT_VARIABLE (fix_demfem.cpp)
  double wdir[3], ws0, ws1;
  // weight v_name: the atom-style variable, its formula, and the variables the fix creates to
  // evaluate it at any reference point: internal-style X, Y, Z and an equal-style copy of the
  // formula with x, y, z replaced by them (setup_weight_variable)
  std::string wvar_name, wvar_formula;
  std::string wvar_ids[4];
  int wvar_index[4];
  std::vector<double> node_w;    // w at the nodes' reference positions (set by build)

  // nodal state [nn][ndof]
  std::vector<double> U, V, A, Fint, Fext, Fnode, Fx, Mw;
  std::vector<int> node_role;     // DEMFEM_NODE_FREE / PRESCRIBED
  std::vector<int> bc_type;       // per DOF: 0 none, 1 value held, 2 velocity held
  std::vector<double> bc_val;
  // held DOFs coupled through a non-diagonal M_eff: constrained solve by a Schur complement
  std::vector<int> hc_dof;        // node DOF index of each coupled held DOF
  std::vector<double> hc_zf, hc_zn;    // columns of M_eff^-1 at them: fit part, node part
  std::vector<double> hc_L;       // Cholesky factor of S = E^T M_eff^-1 E (dense, n_hc^2)
  void setup_held_constraints();
  void apply_held_constraints();

  struct BC {
    std::string target;
    int kind;    // 0 disp, 1 vel, 2 rot
    double val[3];
    int set[3];
  };
  std::vector<BC> bcs;
  struct Load {
    std::string set;
    int kind;    // 0 traction, 1 couple
    double val[3];
  };
  std::vector<Load> loads;

  // coupling slots (replicated): tags sorted, per-slot data
  int nfit, nghost, nprescribed, nfree;
  std::vector<double> fit_q, fit_v, fit_f, fit_fx, fit_a, ghost_q, ghost_v, ghost_f;
  std::vector<double> fit_m, fit_I, ghost_m, ghost_I;
  std::vector<double> commbuf;
  double resid[6];

  // minimize: node DOF index (node * ndof + component) of each extra global DOF (free
  // nodes, no bc), their values at the start of the line search, the step limit dmax
  std::vector<int> min_dofs;
  std::vector<double> min_U0;
  void init_minimize();

  // per-atom state
  double **pa;

  // pair style weight vector
  int weight_index;

  // energies
  double e_strain, e_ext, dissipated, ke_prev;
  int built, restart_nodal;
  double dt_crit;

  // output
  int dump_every;
  std::string dump_file;

  void parse_mesh(int &, int, char **);
  void parse_material(int &, int, char **);
  void read_material_file(const std::string &);
  double weight_at(const double *) const;
  void setup_weight_variable();
  void weight_range_error(double, const double *, const std::string &);
  int region_match(const std::string &, const double *) const;
  void build();
  void set_pair_weights();
  void refit_positions();
  void refit_velocities();
  void apply_bc_values();
  void compute_node_force();
  void pull_back();
  void check_integrators();
  double particle_ke();
  double fe_ke() const;
  void write_mesh(bigint);
  void lib_error(int, const char *, const char *);
};

}    // namespace LAMMPS_NS

#endif
#endif
