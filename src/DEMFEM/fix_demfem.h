/* -*- c++ -*- ----------------------------------------------------------
   DEMFEM package for LAMMPS: fix demfem.
   Couples the DEM particles of the fix group to a linear micropolar FE
   mesh through an overlap region (Regueiro, IMECE2007-42717; the method as
   implemented: doc/src/demfem_formulation.rst; the command:
   doc/src/fix_demfem.rst).  The numerics are in libdemfem (src/DEMFEM/core);
   the class is spread over files with one job each:
     fix_demfem.cpp           hooks, velocity Verlet, energies and outputs
     fix_demfem_input.cpp     fix and fix_modify arguments
     fix_demfem_material.cpp  materials (files, element sets, formulas of
                              the reference position), the FE models
     fix_demfem_weight.cpp    the partition weight, weight v_name formulas, the
                              segment contact weights
     fix_demfem_roles.cpp     roles, slots, operators, and the per-step
                              slot communication (fit, ghosts, pull-back)
     fix_demfem_minimize.cpp  minimize: the free nodal DOFs as extra DOFs
     fix_demfem_body.cpp      body forces, gravity and initial stress; the
                              balance of the reference state
     fix_demfem_output.cpp    dump_mesh, the local array, restart, per-atom
                              state
     fix_demfem_dt.cpp        the critical time step of the coupled system
     fix_demfem_absorb.cpp    the absorbing band: damping of the fine-scale motion
     fix_demfem_dist.cpp      the distributed continuum: the mesh partition, the
                              local elements, point location on them, the coupling
                              zone, the halo exchange
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(demfem,FixDEMFEM);
// clang-format on
#else

#ifndef LMP_FIX_DEMFEM_H
#define LMP_FIX_DEMFEM_H

#include "fix.h"

#include "demfem_element.h"
#include "demfem_material.h"

#include <map>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

struct demfem_mesh;
struct demfem_wfe;
struct demfem_locator;
struct demfem_coupling;
struct demfem_held;
struct demfem_partition;

namespace LAMMPS_NS {

class FixDEMFEM : public Fix {
 public:
  // prestress particles: the measured stress field's values (restart record)
  static constexpr int MEASURED_SIZE = 9 + 27 + 3;
  FixDEMFEM(class LAMMPS *, int, char **);
  ~FixDEMFEM() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void initial_integrate(int) override;
  void post_force(int) override;
  void final_integrate() override;
  void end_of_step() override;
  void post_run() override;
  void reset_dt() override;

  // minimize: the free FE nodal DOFs are extra global minimizer DOFs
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
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  double memory_usage() override;
  void pre_force(int) override;
  void setup_pre_neighbor() override;
  void pre_neighbor() override;
  void min_pre_neighbor() override;

  // the weight of the contact of atoms i and j (owned or ghost) for pair demfem/granular with
  // contact_weight segment: the mean of w over their reference segment when both are in the
  // group, else the mean of their weights (fix_demfem_weight.cpp)
  double segment_weight(int i, int j) const;

  // per-atom output array (f_ID[1] ... f_ID[15]); the role and slot columns mirror the
  // integer arrays `role` and `slot`, which are the state
  enum {
    PA_ROLE = 0, PA_WEIGHT, PA_THETA, PA_X = PA_THETA + 3, PA_SLOT = PA_X + 3,
    PA_GF,    // generalized force (B^T f_y) on the particle's DOFs: force[3], torque[3]
    PA_NCOL = PA_GF + 6
  };
  enum { ROLE_NONE = -1, ROLE_FREE = 0, ROLE_FIT = 1, ROLE_GHOST = 2 };
  // boundary conditions, per nodal DOF: what is held
  enum { HOLD_NONE = 0, HOLD_VALUE = 1, HOLD_VELOCITY = 2 };

 protected:
  // ---- settings (fix_demfem_input.cpp)
  int dim, ndof, npe, nn;
  double inertia_factor;    // I = inertia_factor m r^2
  double damp;              // mass-proportional damping a [1/time]
  int mass_option;          // DEMFEM_MASS_CONSISTENT / LUMPED
  int quad_order;
  std::string overlap_id, particles_id;
  struct BC {
    std::string target;
    int hold;          // HOLD_VALUE or HOLD_VELOCITY
    int first_dof;     // 0: translations (disp, vel), dim: rotations (rot)
    int ncomp;
    int set[3];        // 0: component not constrained (NULL)
    double val[3];
  };
  std::vector<BC> bcs;
  struct Load {
    std::string set;
    int couple;    // 0 traction, 1 surface couple
    double val[3];
  };
  std::vector<Load> loads;
  int dump_every;
  std::string dump_file;

  void parse_args(int, char **);
  static bool is_keyword(const std::string &);
  void parse_mesh(int &, int, char **);
  void parse_subsets(int &, int, char **);
  void check_sets();
  std::set<std::string> node_sets;    // the names of the mesh's node sets
  int modify_node(int, char **);
  int modify_affine(int, char **);

  // ---- the whole mesh, on rank 0 only (null elsewhere), from the mesh keyword to the first
  // run, which sends each rank its piece (setup_partition) and frees it (release_mesh)
  demfem_mesh *mesh;
  int mesh_given;
  void share_mesh_facts();
  demfem_locator *loc;    // of the held elements, through locator(); freed by release_locator
  demfem_locator *locator();
  void release_locator();
  void release_mesh();
  // a located point: its element (mesh id; -1: outside the mesh), the element's nodes (mesh
  // ids) and the shape functions there, the rank that counts the element in sums (the
  // owner of its first node), and whether a node of the element is prescribed
  struct Located {
    int32_t elem;
    int32_t node[DEMFEM_MAX_NPE];
    double N[DEMFEM_MAX_NPE];
    int counter;
    int prescribed;
  };
  // (kinds, if given, adds up the points of each kind on this rank: found by it, by the
  // owner of a face node, by every rank, outside the mesh)
  std::vector<Located> locate_points(const std::vector<double> &, bigint *kinds = nullptr);
  // buffers from this rank to each rank, delivered: what each rank sent this one.  Collective
  std::vector<std::vector<double>> exchange_all(const std::vector<std::vector<double>> &);
  int mesh_type, mesh_elems;    // of the whole mesh, kept when it is freed
  uint64_t mesh_hash;           // mesh_checksum(), a restart's check
  demfem_coupling *cpl;
  demfem_held *held;

  // ---- formulas of the reference position X (fix_demfem_weight.cpp): an atom-style
  // variable of x, y, z, evaluated at any point through an equal-style copy
  struct RefFormula {
    std::string var;        // the atom-style variable (name without v_)
    std::string formula;    // its formula
    std::string eq_id;      // the equal-style copy in the reference coordinates
    int eq_index = -1;
  };
  std::string xyz_ids[3];    // the internal-style variables that hold X
  int xyz_index[3];
  mutable int ref_failed;    // a formula failed at some point on this rank
  void setup_ref_formula(RefFormula &, const std::string &, const std::string &);
  double eval_ref_formula(const RefFormula &, const double *, std::string *) const;

  // ---- materials (fix_demfem_material.cpp)
  struct MaterialSpec {
    demfem_material constants;    // NaN where a formula gives the constant
    RefFormula var[8];            // lambda mu kappa alpha beta gamma rho j: v_name or none
    std::string elem_set;         // the element set it is for ("": the whole mesh)
    std::string source;           // "file F" or "constants"
    std::string what() const;
  };
  std::vector<MaterialSpec> materials;    // [0]: the whole mesh, then element sets in order
  double uniform_rho;                     // the mesh's density; NaN when it varies
  void parse_material(int &, int, char **);
  void check_materials();
  void read_material_file(const std::string &, demfem_material &);
  std::string read_material_lines(FILE *, const std::string &, demfem_material &);
  std::vector<demfem_material> held_materials();

  // ---- the partition weight (fix_demfem_weight.cpp)
  static constexpr int WEIGHT_VARIABLE = 16;    // weight v_name (the core's profiles are 0-2)
  int wprofile;    // DEMFEM_WEIGHT_STEP/LINEAR/CUBIC, or WEIGHT_VARIABLE
  double wdir[3], ws0, ws1;
  RefFormula wvar;               // weight v_name
  int weight_index;              // the pair style's weight vector

  double weight_at(const double *, std::string *) const;
  std::string weight_range_message(double, const double *, const std::string &,
                                   const std::string &) const;
  void check_ghost_weights();
  std::vector<double> ghost_w;    // the owners' pair weights, sent to the ghosts

  // ---- segment contact weights (fix_demfem_weight.cpp)
  int contact_segment;              // contact_weight segment (1) or mean (0)
  double h_ref[6], boxlo_ref[3];    // the box of the reference positions (domain->h layout)
  std::vector<double> seg_X;        // [nall][3] reference positions in the current images
  int comm_mode;                    // what pack_forward_comm sends: COMM_WEIGHT, COMM_REFERENCE
  enum { COMM_WEIGHT, COMM_REFERENCE };
  // weight v_name: beta by tag pair (lower tag first), computed once per pair
  mutable std::map<std::pair<tagint, tagint>, double> seg_cache;
  void refresh_segment_reference();
  void ref_box_wrap(double *) const;
  void segment_ends(int, int, double *, double *) const;
  double variable_segment_weight(int, int, std::string *) const;

  // ---- body forces and initial stress (fix_demfem_body.cpp)
  enum { PRESTRESS_NONE, PRESTRESS_COMPONENTS, PRESTRESS_LITHOSTATIC, PRESTRESS_PARTICLES };
  std::string gravity_id;          // fix gravity of the particles (gravity keyword)
  class Fix *gravity_fix;
  double gvec[3];                  // its acceleration at this step
  std::string body_arg[6];         // body force then couple density: a number or v_name
  int body_var[6];                 // the equal-style variable, or -1 (constant)
  double body_val[6];              // the value at this step
  int have_body;
  int prestress_mode;
  double prestress_val[6];         // components xx yy (zz) xy (xz yz): a number, or
  RefFormula prestress_var[6];     // the atom-style variable
  double litho_K0, litho_s0, litho_q;
  // prestress particles: the measured stress sigma(X) = mean + grad (X - center)
  // (grad = 0 unless "linear"), kept in the restart file
  double sigma_measured[MEASURED_SIZE];    // mean [9], grad [9][3] (d sigma_k / d X_d), center [3]
  int sigma_measured_set;
  int prestress_linear;            // prestress particles linear
  double sigma0_covered[9];        // the continuum's initial stress, mean over covered elements
  int balance_pending;             // report the balance of the reference at the next setup
  std::vector<double> F0;          // int (1 - w) B^T sigma0 dV, constant [owned][ndof]
  std::vector<double> Fbody;       // the body loads at this step [owned][ndof]

  void parse_body(int &, int, char **);
  void parse_prestress(int &, int, char **);
  void init_body();
  void setup_prestress();
  std::vector<char> covered_elements() const;
  std::vector<double> element_volumes() const;
  bool packing_stress(double *, double &, double &, double &, double * = nullptr);
  bool linear_stress_fit(const double *, const double *, const std::vector<char> &, double *) const;
  bool equilibrate_gradient(double *, const double[3][3]) const;
  std::string gradient_text(const double *) const;
  void update_body_loads();
  void weight_gravity();
  double gravity_share_energy();
  void setup_reference();
  void check_prestress_balance();
  void report_balance();
  // the reference's contacts at the first setup, for report_balance: the group's contacts and
  // the sum of their |F| (all ranks), and the packing's mean stress in the covered elements
  struct PackingFigures {
    double force_sum, contacts;
    bool measured;
    double sigma[9], vol, ncontact, scatter;
  } reference_packing;

  // ---- nodal state [stored rows][ndof] (no rows before the first run): the rows are this
  // rank's local nodes (lnode: owned, then halo), then the nodes of Z that are not local
  // (zextra); stored_row() and stored_node() map between mesh nodes and rows.  The masses,
  // loads and the step's FE forces [owned nodes][ndof]
  std::vector<double> U, V, A, Fx;
  std::vector<double> restart_state;    // U then V [nn][ndof] from a restart: rank 0's, until
                                        // the partition
  std::vector<double> restart_rows;     // [stored rows][2 ndof] U, V of each: until setup_storage
  std::vector<double> Mw;        // the weighted lumped mass (and rotational inertia)
  std::vector<double> Fext;      // the face loads
  std::vector<double> Vw;        // int (1 - w) N_a dV, per DOF (body force densities)
  std::vector<double> Fnode;     // the FE nodal forces of the step
  // per stored row (the local rows from the partition on, Z's other rows from setup_zone):
  // the role (DEMFEM_NODE_FREE / PRESCRIBED), the holds (HOLD_* [rows][ndof]), the weight w,
  // the reference position [rows][dim]; the minimizer's extra DOF of each stored DOF (mesh
  // order), or -1
  std::vector<int> row_role, row_hold, row_extra;
  std::vector<double> row_w, row_X;

  // ---- roles and slots (fix_demfem_roles.cpp); slot arrays replicated, by sorted atom ID
  int nfit, nghost, nprescribed, nfree;
  std::vector<double> fit_q, fit_v, fit_f, fit_fx, fit_a, ghost_q, ghost_v, ghost_f;
  std::vector<double> fit_m, fit_I, ghost_m, ghost_I;
  std::vector<double> commbuf;
  double resid[6];
  std::vector<size_t> held_dofs;    // the held DOFs of the stored rows (row * ndof + component)
  std::vector<int> held_hold;       // their HOLD_VALUE or HOLD_VELOCITY
  std::vector<double> held_val;     // their bc values

  void build();
  void setup_local_nodes();
  void check_roles();
  std::vector<Located> assign_roles();
  void assign_slots(const std::vector<Located> &);
  void setup_bcs();
  void setup_loads();
  int region_match(const std::string &, const double *) const;
  void reference_in_box(int, double *) const;
  void wrap_into_box(double *) const;
  static void wrap_periodic(const double *h, const double *lo, const int *periodic, double *X);
  void set_pair_weights();
  void refit_positions();
  void refit_zone_positions();
  void refit_velocities();
  void apply_bc_values();
  void compute_node_force();
  void pull_back(const double * = nullptr);

  // ---- the distributed continuum (fix_demfem_dist.cpp; demfem_formulation.rst, section 13).
  // The nodal state is stored for this rank's local nodes and Z only; an owner's rows are
  // current (the halo's after exchange_halo); no rank holds the whole mesh's state.
  demfem_partition *part;    // owner computes: the held elements and nodes, exchange lists
  demfem_mesh *lmesh;        // the held elements in the local numbering (none: null)
  demfem_wfe *lwfe;          // their weighted FE model (the only one): forces, masses, loads
  int elem_counts[6];        // elements: not cut, cut fitted, pointwise; full, blended, empty
  std::vector<int> lnode;    // [local nodes] global id: the owned nodes, then the halo
  int nowned;
  std::vector<int> int_nodes;    // the nodes this rank integrates: owned outside Z, then Z
  std::vector<int> int_rows;     // their stored rows
  int nown_out;                  // how many of them are owned outside Z (their rows: < nowned)
  std::vector<double> Floc;      // the held elements' internal forces [local nodes][ndof]
  // the coupling zone Z (replicated): prescribed nodes, every node of an element that holds a
  // ghost or fit particle, the absorbing band's nodes; cpl and held are in its numbering
  std::vector<int> znode;     // [nz] global ids, increasing
  std::vector<int> zextra;    // the nodes of Z that are not local, increasing (rows after lnode)
  std::vector<int> zrow;      // [nz] stored row of each node of Z
  std::vector<int> zslot;     // [stored rows] position in Z, or -1
  std::vector<double> zu, zr;    // [nz][ndof] scratch
  std::vector<int> halo_off;        // [2 nbr + 1]: send then receive offsets (nodes)
  std::vector<double> halo_buf;
  std::vector<MPI_Request> halo_req;    // [2 nbr]: receives then sends
  double e_local[3];   // this rank's strain, load-potential and F0.U sums
  int e_reduced;       // e_strain, e_ext hold their sums (since the last compute_node_force)
  // the global array's row of one node, fetched from its owner (compute_array), kept until the
  // nodal state changes (-1: none)
  int row_cache_node;
  std::vector<double> row_cache;

  void setup_partition();
  void setup_zone(const std::vector<int32_t> &, const std::vector<int32_t> &);
  void setup_storage();
  void number_min_dofs();
  int stored_row(int) const;
  int stored_node(int) const;
  int zone_index(int) const;
  void make_local_model();
  void check_continuum_mass();
  void exchange_halo(double *);
  std::vector<double> allgather(const std::vector<double> &, std::vector<int> * = nullptr);
  static std::vector<int> record_order(const std::vector<double> &, int);
  std::vector<double> gather_to_root(const double *, int);
  std::vector<double> gather_owned(const double *, int);
  std::vector<int32_t> gather_elements();
  void fetch_row(int, double *);
  void to_zone(const double *, double *) const;
  void from_zone(const double *, double *) const;
  double diagonal_acceleration(size_t, double) const;
  bool zone_mass_solve(const double *, const double *, double *, double *, std::string *);
  std::string zone_message(const char *) const;
  void zone_error(const char *, const char *);
  void zone_step_error(const char *, const char *);
  // the ranks of the zone's per-step reductions (members: zmember; elsewhere zcomm is null)
  MPI_Comm zcomm;
  int zmember, zone_ranks;
  int zone_changes, zone_ranks_range[2];    // during a run: the changes, the fewest and most ranks
  int zone_member() const;
  void update_zone_comm();
  void continuum_energies();
  void report_partition();

  // ---- per-atom state
  double **pa;
  int *role, *slot;
  int restart_found_elsewhere;    // read_restart left a fix demfem record (constructor)
  int restart_record_present();

  // ---- minimize (fix_demfem_minimize.cpp): the extra global DOFs are the free nodal DOFs
  // without a bc, in mesh order (nmin_dofs, the same on every rank); of those this rank
  // stores: the extra DOF (min_extra) and the stored DOF (min_stored, row * ndof +
  // component), the owned ones first (nmin_owned); their values at the start of the line
  // search; the extra DOFs' forces, summed over the owners (replicated, as LAMMPS's extra
  // global DOFs are)
  int nmin_dofs, nmin_owned;    // (nmin_dofs: set with row_extra)
  std::vector<int> min_extra;
  std::vector<size_t> min_stored;
  std::vector<double> min_U0, min_force;
  void init_minimize();

  // ---- integration, energies
  double dtv, dtf;
  double e_strain, e_ext, dissipated, ke_prev;    // e_strain, e_ext: continuum_energies()
  int built, restart_nodal;
  double dt_crit;
  void check_integrators();
  int atoms_shared_with(const Fix *) const;
  double particle_ke_local() const;
  double fe_ke_local() const;
  double particle_ke();
  double fe_ke();
  double total_ke();
  double pair_energy();

  // ---- the critical time step of the coupled system (fix_demfem_dt.cpp)
  struct DtState {
    std::vector<double> x;    // the atoms' positions [nlocal][3] that the differences perturb
    double rmin;              // the smallest radius of the group's particles
  };
  double dt_crit_resid, dt_crit_cost;    // residual bound / estimate, seconds it took
  int dt_lanczos_iter;
  std::vector<double> dt_work_u, dt_work_f;
  void check_critical_dt();
  std::string estimate_critical_dt();
  size_t dt_offset_fit() const;
  size_t dt_offset_node() const;
  size_t dt_offset_zone() const;
  double dt_dot(const std::vector<double> &, const std::vector<double> &);
  bool dt_mass_solve(const std::vector<double> &, std::vector<double> &, std::string &);
  void dt_stiffness(const std::vector<double> &, std::vector<double> &, const DtState &);

  // ---- the absorbing band (fix_demfem_absorb.cpp): gamma(X) = 0 for X.n <= s0, ramped to
  // absorb_gamma at s1 (absorb_gamma = 0: off); Rayleigh damping of v - v^h of free particles
  static constexpr double ABSORB_GAMMA_DT = 0.5;    // warn above this gamma dt
  double absorb_gamma, absorb_dir[3], absorb_s0, absorb_s1;
  // the ramp's shape p(t), gamma = absorb_gamma p(t), t = (X.n - s0)/(s1 - s0) in (0, 1)
  enum AbsorbRamp { RAMP_CUBIC, RAMP_LINEAR, RAMP_STEP };
  int absorb_ramp;
  struct AbsorbAtom {
    int i;                       // local atom index (valid from post_force to the next step)
    int32_t elem;                // the element of band_mesh that contains X
    int zn[DEMFEM_MAX_NPE];      // the positions of its nodes in Z (absorb_zone_nodes)
    double N[DEMFEM_MAX_NPE];    // shape functions at X
    double cm, cI;               // gamma w m / ftm2v, gamma w I / ftm2v
    double s[6];                 // fine-scale velocity after the last kick [ndof]
    double g[6];                 // the damping force (s at the force evaluation times cm, cI)
  };
  std::vector<AbsorbAtom> absorb_list;    // this rank's band, rebuilt every post_force
  // element and shape functions of each band atom met so far, by tag: X does not change, so
  // each atom is located once, not at every step (cleared when the roles are set)
  std::unordered_map<tagint, AbsorbAtom> absorb_site;
  std::vector<int> absorb_nodes;          // the nodes of the band's elements (fixed; in Z)
  // the band's elements (those holding a band particle at the build; in increasing id) as a
  // mesh on absorb_nodes, and its locator: a particle that migrates is located there
  demfem_mesh *band_mesh;
  demfem_locator *band_loc;
  std::vector<double> absorb_fz;          // this rank's band forces on Z's nodes [nz][ndof]
  double absorbed;                        // work of the absorbing forces, this rank's share
  void parse_absorb(int &, int, char **);
  double absorb_gamma_at(const double *) const;
  double absorb_gamma_of(int, double *) const;
  void absorb_band(std::vector<AbsorbAtom> &);
  void absorb_fine(const AbsorbAtom &, double *) const;
  void absorb_zone_nodes(AbsorbAtom &) const;
  void absorb_setup();
  void absorb_check_dt();
  void absorb_forces();
  void absorb_book();
  double absorbed_work();
  double absorb_fine_ke();

  // ---- output (fix_demfem_output.cpp)
  // the local array: the global array's rows of the nodes this rank owns, one block (a
  // numpy view from Python), refreshed every local_freq steps (fix_modify local_every) and
  // between runs
  std::vector<double> local_block;
  std::vector<double *> local_rows;
  // the global array's row of a node from its values; of a stored row (fix_demfem.cpp)
  void node_row(const double *, int, const double *, const double *, const double *,
                double *) const;
  void stored_node_row(int, double *) const;
  void init_local_array();
  void alloc_local_array(int);
  void refresh_local_array();
  void check_dump_mesh();
  void write_mesh(bigint);
  uint64_t mesh_checksum() const;
  void lib_error(const char *, const char *);
  static void flush_output(class LAMMPS *);
  void error_at_min_tag(const char *, int, tagint, const std::string &);    // (FLERR first)
};

}    // namespace LAMMPS_NS

#endif
#endif
