/* ----------------------------------------------------------------------
   DEMFEM package for LAMMPS: fix demfem -- the energy-partition weight w(X)
   at reference points (particles, nodes, quadrature points): the built-in
   profiles of libdemfem, or an atom-style variable of x, y, z (weight
   v_name); the check that the pair style sees the weights of ghost atoms;
   and the segment contact weights (contact_weight segment) that the pair
   style asks for.  doc/src/demfem_formulation.rst, sections 4 and 4.1.
------------------------------------------------------------------------- */

#include "fix_demfem.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "exceptions.h"
#include "force.h"
#include "input.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair.h"
#include "utils.h"
#include "variable.h"

#include "demfem_contact_types.h"
#include "demfem_coupling.h"

#include <cctype>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>

using namespace LAMMPS_NS;

namespace {
/* weight v_name needs the formula of an atom-style variable, to evaluate it at points that are
   not atoms (nodes, quadrature points).  Variable has no public accessor for it:
   Variable::retrieve() returns nullptr for atom-style variables, in LAMMPS 29Sep2021 and in
   4 Jul 2026 alike, and only the class Info reads it (to print it).  atom_formula() reads it
   from the members that hold it, which differ (a feature test on variable.h,
   cmake/LAMMPSFeatures.cmake, says which this LAMMPS has):
   - the protected std::vector<VarInfo> variables (2026), reached through a pointer to member
     formed in a derived class, as C++ allows for protected members ([class.protected]); the
     style is the public get_style(), by name;
   - the private char ***data and int *style (2021), read through pointers to members formed in
     an explicit template instantiation, where access checking does not apply (C++11
     [temp.explicit] p12).
   Both are well defined C++; should LAMMPS rename or retype them, this fails to compile instead
   of misbehaving.  This is the only place where DEMFEM reads non-public LAMMPS state. */
#ifdef DEMFEM_HAVE_VARIABLE_VARINFO
struct VariableFormula : Variable {
  static const char *of(Variable *var, int ivar)
  {
    return (var->*&VariableFormula::variables)[ivar].data[0];
  }
};
// the formula of atom-style variable ivar, nullptr if ivar is not atom-style
const char *atom_formula(Variable *var, int ivar)
{
  const char *style = var->get_style(ivar);
  return (style && strcmp(style, "atom") == 0) ? VariableFormula::of(var, ivar) : nullptr;
}
#else
template <typename Tag, typename Tag::type M> struct PrivateMember {
  friend typename Tag::type member_ptr(Tag) { return M; }
};
struct VariableData {
  typedef char ***Variable::*type;
  friend type member_ptr(VariableData);
};
struct VariableStyle {
  typedef int *Variable::*type;
  friend type member_ptr(VariableStyle);
};
template struct PrivateMember<VariableData, &Variable::data>;
template struct PrivateMember<VariableStyle, &Variable::style>;
// the formula of atom-style variable ivar, nullptr if ivar is not atom-style
const char *atom_formula(Variable *var, int ivar)
{
  if ((var->*member_ptr(VariableStyle()))[ivar] != Variable::ATOM) return nullptr;
  return (var->*member_ptr(VariableData()))[ivar][0];
}
#endif

// what a weight formula may use besides x, y, z, numbers, operators and v_name of equal-style
// variables: the pure math functions of LAMMPS formulas (not random, normal or the
// time-dependent ramp, stagger, logfreq*, stride*, vdisplace, swiggle, cwiggle) and constants
const std::set<std::string> WEIGHT_FUNCTIONS = {"sqrt", "exp",   "ln",   "log",   "abs",
                                                "sin",  "cos",   "tan",  "asin",  "acos",
                                                "atan", "atan2", "ceil", "floor", "round"};
const std::set<std::string> WEIGHT_CONSTANTS = {"PI", "yes", "no", "on", "off", "true", "false"};
}    // namespace

/* ----------------------------------------------------------------------
   w at reference point X (weight v_name: see eval_ref_formula for *problem)
------------------------------------------------------------------------- */

double FixDEMFEM::weight_at(const double *X, std::string *problem) const
{
  if (wprofile == WEIGHT_VARIABLE) return eval_ref_formula(wvar, X, problem);
  double w;
  demfem_weight_at((demfem_weight_profile) wprofile, dim, X, wdir, ws0, ws1, &w, nullptr, nullptr);
  return w;
}

/* ----------------------------------------------------------------------
   a formula of the reference position X at any point (the weight v_name,
   the prestress components): check that the atom-style variable is a
   function of x, y, z only and create the variables that evaluate it at any
   X: internal-style demfem_ID_x, _y, _z (shared) and an equal-style
   demfem_ID_<suffix>, the formula with the whole identifiers x, y, z
   replaced by v_demfem_ID_x ...  Why not the atom-style variable itself:
   Variable::compute_atom() evaluates only at the atoms' current positions,
   and these fields are needed at the nodes and quadrature points too, where
   contacts and elements must see the same partition.  Evaluating one
   equal-style copy at every point (particles included) gives that: the same
   formula through the same evaluator, and the reference positions X instead
   of the current x.  `what` names the formula in messages ("weight").
------------------------------------------------------------------------- */

void FixDEMFEM::setup_ref_formula(RefFormula &rf, const std::string &what,
                                  const std::string &suffix)
{
  Variable *var = input->variable;
  const int ivar = var->find(rf.var.c_str());
  if (ivar < 0) error->all(FLERR, "Fix demfem: {} variable {} does not exist", what, rf.var);
  const char *formula = atom_formula(var, ivar);
  if (!formula)
    error->all(FLERR, "Fix demfem: {} variable {} is not an atom-style variable (variable {} "
               "atom \"formula of x, y, z\")", what, rf.var, rf.var);
  rf.formula = formula;
  rf.eq_id = fmt::format("demfem_{}_{}", id, suffix);
  for (int d = 0; d < 3; d++) xyz_ids[d] = fmt::format("demfem_{}_{}", id, "xyz"[d]);

  // rewrite, token by token as Variable::evaluate() reads them
  const std::string &f = rf.formula;
  auto is = [&](size_t j, int (*cls)(int)) { return j < f.size() && cls((unsigned char) f[j]); };
  auto reject = [&](const std::string &use) {
    error->all(FLERR, "Fix demfem: {} variable {} must be a function of the reference "
               "coordinates x, y, z only, but its formula \"{}\" uses {} (allowed: x, y, z, "
               "numbers, operators, parentheses, the functions sqrt exp ln log abs sin cos tan "
               "asin acos atan atan2 ceil floor round, PI, and v_name of equal-style variables)",
               what, rf.var, f, use);
  };
  std::string out;
  size_t i = 0;
  while (i < f.size()) {
    const char c = f[i];
    if (is(i, isdigit) || c == '.') {    // a number, with an exponent
      size_t j = i;
      while (is(j, isdigit) || (j < f.size() && f[j] == '.')) j++;
      if (j < f.size() && (f[j] == 'e' || f[j] == 'E')) {
        j++;
        if (j < f.size() && (f[j] == '+' || f[j] == '-')) j++;
        while (is(j, isdigit)) j++;
      }
      out += f.substr(i, j - i);
      i = j;
    } else if (is(i, isalpha) || c == '_') {    // a word
      size_t j = i;
      while (is(j, isalnum) || (j < f.size() && f[j] == '_')) j++;
      const std::string word = f.substr(i, j - i);
      size_t k = j;
      while (is(k, isspace)) k++;
      const char next = (k < f.size()) ? f[k] : '\0';
      if (next == '[') reject(fmt::format("'{}[' (an indexed value)", word));
      if (word == "x" || word == "y" || word == "z") {
        out += "v_" + xyz_ids[word[0] - 'x'];
      } else if (next == '(' && WEIGHT_FUNCTIONS.count(word)) {
        out += word;
      } else if (next != '(' && WEIGHT_CONSTANTS.count(word)) {
        out += word;
      } else if (word.compare(0, 2, "v_") == 0 && next != '(') {
        const int jvar = var->find(word.c_str() + 2);
        if (jvar < 0) reject(fmt::format("{}, which does not exist", word));
        if (var->atomstyle(jvar) || var->vectorstyle(jvar))
          reject(fmt::format("{}, a per-atom or vector-style variable", word));
        out += word;
      } else if (next == '(')
        reject(fmt::format("the function {}()", word));
      else
        reject(fmt::format("'{}'", word));
      i = j;
    } else if (c == '[')
      reject("'[' (an indexed value)");
    else {
      out += c;
      i++;
    }
  }

  // internal-style variables are created once (redefining one is not needed)
  for (int d = 0; d < 3; d++) {
    if (var->find(xyz_ids[d].c_str()) < 0) {
      std::string n = xyz_ids[d], s = "internal", v = "0.0";
      char *args[3] = {&n[0], &s[0], &v[0]};
      var->set(3, args);
    }
    xyz_index[d] = var->find(xyz_ids[d].c_str());
    if (xyz_index[d] < 0 || !var->internalstyle(xyz_index[d]))
      error->all(FLERR, "Fix demfem: variable {} exists and is not internal-style", xyz_ids[d]);
  }
  std::string n = rf.eq_id, s = "equal";
  char *args[3] = {&n[0], &s[0], &out[0]};
  var->set(3, args);
  rf.eq_index = var->find(rf.eq_id.c_str());
  if (rf.eq_index < 0 || !var->equalstyle(rf.eq_index))
    error->all(FLERR, "Fix demfem: variable {} exists and is not equal-style", rf.eq_id);
  if (comm->me == 0)
    utils::logmesg(lmp, "Fix demfem {}: {} = atom-style variable {} = {}, evaluated at "
                   "reference positions X as variable {} equal \"{}\"\n", id, what, rf.var,
                   rf.formula, rf.eq_id, out);
}

/* ----------------------------------------------------------------------
   a reference formula at X.  A failure of the formula (sqrt or log of a
   negative number, division by 0: Variable's error->one) is caught and
   returned in *problem with NaN, so that the caller can raise it on all
   ranks: an error->one would abort through MPI_Abort and lose the message in
   a batch run.
------------------------------------------------------------------------- */

double FixDEMFEM::eval_ref_formula(const RefFormula &rf, const double *X,
                                   std::string *problem) const
{
  // after a failure the Variable stays marked as being evaluated, and evaluating it again
  // would be a collective error->all ("circular dependency") on this rank alone: a hang
  if (ref_failed) return std::nan("");
  Variable *var = input->variable;
  for (int d = 0; d < 3; d++) var->internal_set(xyz_index[d], X[d]);
  try {
    return var->compute_equal(rf.eq_index);
  } catch (LAMMPSException &e) {
    ref_failed = 1;
    // (message is protected in 2026).  Not part of it: the rank that met the error, so that
    // the fix's message is the same whatever the rank count, and the "Last command" line
    // that 29Sep2021 appends
    std::string text = e.what();
    text = utils::trim(text.substr(0, text.find('\n')));
    const std::string on_proc = "ERROR on proc ";
    const size_t colon = text.find(": ");
    if (text.compare(0, on_proc.size(), on_proc) == 0 && colon != std::string::npos)
      text.erase(0, colon + 2);
    if (problem) *problem = text;
    return std::nan("");
  }
}

// w outside [0, 1] or not a number (only weight v_name can give one) at `where`; `why` is the
// formula's own error, if it had one
std::string FixDEMFEM::weight_range_message(double w, const double *X, const std::string &where,
                                            const std::string &why) const
{
  if (!why.empty())
    return fmt::format("Fix demfem: weight variable {} cannot be evaluated at {}, reference point "
                       "({}, {}, {}): {}", wvar.var, where, X[0], X[1], X[2], why);
  return fmt::format("Fix demfem: weight variable {} is {} at {}, reference point ({}, {}, {}); "
                     "a weight must lie in [0, 1]", wvar.var, w, where, X[0], X[1], X[2]);
}

/* ----------------------------------------------------------------------
   the pair style reads the weights of ghost atoms too, which only 'fix
   property/atom ... ghost yes' communicates.  Without it the ghost copies
   keep stale values and contacts across subdomain (and periodic) boundaries
   are weighted wrongly; no error would follow.  Checked at every setup by
   sending the owners' values to the ghosts and comparing.
------------------------------------------------------------------------- */

void FixDEMFEM::check_ghost_weights()
{
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  ghost_w.assign(nall, 0.0);
#ifdef DEMFEM_HAVE_FORWARD_COMM_FIX
  comm->forward_comm_fix(this);
#else
  comm->forward_comm(this);
#endif
  const double *w = atom->dvector[weight_index];
  tagint first = MAXTAGINT;
  for (int j = nlocal; j < nall; j++)
    if (ghost_w[j] != w[j] && atom->tag[j] < first) first = atom->tag[j];
  tagint first_all;
  MPI_Allreduce(&first, &first_all, 1, MPI_LMP_TAGINT, MPI_MIN, world);
  if (first_all != MAXTAGINT)
    error->all(FLERR, "Fix demfem: the pair weight vector is not communicated to ghost atoms (the "
               "ghost copy of atom {} differs from its owner's); define it with 'fix ID all "
               "property/atom d_name ghost yes'", first_all);
}

int FixDEMFEM::pack_forward_comm(int n, int *list, double *buf, int pbc_flag, int *pbc)
{
  if (comm_mode == COMM_WEIGHT) {
    const double *w = atom->dvector[weight_index];
    for (int k = 0; k < n; k++) buf[k] = w[list[k]];
    return n;
  }
  // a periodic image's reference position: shifted by the reference box's periods, as LAMMPS
  // shifts x by the current ones (AtomVec::pack_comm)
  double sh[3] = {0.0, 0.0, 0.0};
  if (pbc_flag) {
    sh[0] = pbc[0] * h_ref[0] + pbc[5] * h_ref[5] + pbc[4] * h_ref[4];
    sh[1] = pbc[1] * h_ref[1] + pbc[3] * h_ref[3];
    sh[2] = pbc[2] * h_ref[2];
  }
  int m = 0;
  for (int k = 0; k < n; k++)
    for (int d = 0; d < 3; d++) buf[m++] = seg_X[3 * (size_t) list[k] + d] + sh[d];
  return m;
}

void FixDEMFEM::unpack_forward_comm(int n, int first, double *buf)
{
  if (comm_mode == COMM_WEIGHT) {
    for (int k = 0; k < n; k++) ghost_w[first + k] = buf[k];
    return;
  }
  int m = 0;
  for (int k = 0; k < n; k++)
    for (int d = 0; d < 3; d++) seg_X[3 * (size_t) (first + k) + d] = buf[m++];
}

/* ----------------------------------------------------------------------
   segment contact weights (demfem_formulation.rst, section 4.1).  The pair
   style asks for beta_ij of every contact, with j owned or a ghost, so the
   fix keeps the reference positions of owned and ghost atoms, seg_X, in the
   images the atoms have now: X - image h_ref for an owned atom (X is the
   unwrapped reference position, h_ref the box it was unwrapped in), sent to
   the ghosts with the reference box's periods.  Then X_j - X_i is the
   reference bond vector of the pair the neighbor list holds, whatever the
   box has become since.  Refreshed whenever the ghosts change (neighbor list
   builds); X is per-atom state that migrates and is in restart files, h_ref
   is in the global restart record.
------------------------------------------------------------------------- */

void FixDEMFEM::refresh_segment_reference()
{
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  seg_X.resize(3 * (size_t) nall + 3);
  const imageint *image = atom->image;
  for (int i = 0; i < nlocal; i++) {
    const int ix = (image[i] & IMGMASK) - IMGMAX;
    const int iy = (image[i] >> IMGBITS & IMGMASK) - IMGMAX;
    const int iz = (image[i] >> IMG2BITS) - IMGMAX;
    double *X = &seg_X[3 * (size_t) i];
    X[0] = pa[i][PA_X] - (ix * h_ref[0] + iy * h_ref[5] + iz * h_ref[4]);
    X[1] = pa[i][PA_X + 1] - (iy * h_ref[1] + iz * h_ref[3]);
    X[2] = pa[i][PA_X + 2] - iz * h_ref[2];
  }
  comm_mode = COMM_REFERENCE;    // comm_forward is 3 with segment weights (constructor)
#ifdef DEMFEM_HAVE_FORWARD_COMM_FIX
  comm->forward_comm_fix(this);
#else
  comm->forward_comm(this);
#endif
  comm_mode = COMM_WEIGHT;

  // weight v_name: the weights of the new pairs of the neighbor list, here, where every rank
  // is, so that a formula that fails along a segment is an error on all ranks (an error on
  // one rank inside the pair style's loop would abort and, with LAMMPS 29Sep2021, lose the
  // message)
  if (wprofile != WEIGHT_VARIABLE || !force->pair || !force->pair->list) return;
  const NeighList *list = force->pair->list;
  const int *mask = atom->mask;
  const tagint *tag = atom->tag;
  tagint bad = MAXTAGINT;
  std::string bad_msg;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    if (!(mask[i] & groupbit)) continue;
    for (int jj = 0; jj < list->numneigh[i]; jj++) {
      const int j = list->firstneigh[i][jj] & NEIGHMASK;
      if (!(mask[j] & groupbit)) continue;
      std::string why;
      variable_segment_weight(i, j, &why);
      if (!why.empty() && std::min(tag[i], tag[j]) < bad) bad = std::min(tag[i], tag[j]), bad_msg = why;
    }
  }
  error_at_min_tag(FLERR, bad, bad_msg);
}

void FixDEMFEM::pre_force(int /*vflag*/)
{
  if (contact_segment && neighbor->ago == 0) refresh_segment_reference();
}

// X into the reference box along its periodic dimensions (as reference_in_box)
void FixDEMFEM::ref_box_wrap(double *X) const
{
  wrap_periodic(h_ref, boxlo_ref, domain->periodicity, X);
}

namespace {
// adaptive quadrature of weight v_name along a segment: the absolute tolerance on beta
constexpr double SEGMENT_TOL = 1e-10;
}    // namespace

// the reference segment of atoms i and j from the one with the smaller ID, its end put into the
// reference box: the same beta on every rank and for every image of the pair
void FixDEMFEM::segment_ends(int i, int j, double *Xa, double *Xb) const
{
  const tagint *tag = atom->tag;
  const int a = (tag[i] < tag[j]) ? i : j, b = (a == i) ? j : i;
  for (int d = 0; d < 3; d++) Xa[d] = seg_X[3 * (size_t) a + d];
  ref_box_wrap(Xa);
  for (int d = 0; d < 3; d++) Xb[d] = Xa[d] + (seg_X[3 * (size_t) b + d] - seg_X[3 * (size_t) a + d]);
}

double FixDEMFEM::segment_weight(int i, int j) const
{
  const double *w = atom->dvector[weight_index];
  const int *mask = atom->mask;
  if (!(mask[i] & groupbit) || !(mask[j] & groupbit)) return demfem_contact_weight(w[i], w[j]);
  if (wprofile == WEIGHT_VARIABLE) {
    std::string why;
    const double beta = variable_segment_weight(i, j, &why);
    if (!why.empty()) error->one(FLERR, why);    // not met: refresh_segment_reference() saw it
    return beta;
  }
  double Xa[3], Xb[3], len = 0.0, sa = 0.0, sb = 0.0;
  segment_ends(i, j, Xa, Xb);
  for (int d = 0; d < dim; d++) {
    len += wdir[d] * wdir[d];
    sa += Xa[d] * wdir[d];
    sb += Xb[d] * wdir[d];
  }
  len = std::sqrt(len);
  return demfem_segment_weight_profile((demfem_weight_profile) wprofile, sa / len, sb / len, ws0,
                                       ws1);
}

// weight v_name: beta of atoms i and j (in the group) from the cache, or by adaptive quadrature
// (then cached); a failure is returned in *why, with NaN
double FixDEMFEM::variable_segment_weight(int i, int j, std::string *why) const
{
  const tagint *tag = atom->tag;
  const auto key = std::make_pair(std::min(tag[i], tag[j]), std::max(tag[i], tag[j]));
  const auto found = seg_cache.find(key);
  if (found != seg_cache.end()) return found->second;
  double Xa[3], Xb[3];
  segment_ends(i, j, Xa, Xb);
  struct Ctx {
    const FixDEMFEM *fix;
    std::string problem;
  } ctx = {this, ""};
  auto fn = [](const double *X, void *c) {
    auto *cx = static_cast<Ctx *>(c);
    double Xw[3] = {X[0], X[1], X[2]};
    cx->fix->ref_box_wrap(Xw);
    return cx->fix->eval_ref_formula(cx->fix->wvar, Xw, &cx->problem);
  };
  double beta;
  demfem_error err;
  if (demfem_segment_weight_adaptive(dim, Xa, Xb, fn, &ctx, SEGMENT_TOL, &beta, nullptr, &err)) {
    *why = fmt::format("Fix demfem: weight variable {} along the reference segment of atoms {} "
                       "and {}: {}{}", wvar.var, key.first, key.second, err.message,
                       ctx.problem.empty() ? "" : " (" + ctx.problem + ")");
    return std::nan("");
  }
  if (!(beta >= -SEGMENT_TOL && beta <= 1.0 + SEGMENT_TOL)) {
    *why = fmt::format("Fix demfem: weight variable {} has the mean {} along the reference "
                       "segment of atoms {} and {}; a weight must lie in [0, 1]", wvar.var, beta,
                       key.first, key.second);
    return std::nan("");
  }
  beta = std::min(1.0, std::max(0.0, beta));
  seg_cache[key] = beta;
  return beta;
}
