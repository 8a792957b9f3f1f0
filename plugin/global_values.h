/* ----------------------------------------------------------------------
   Global values named as fix ave/time names them: c_ID, c_ID[k] (a
   compute's global scalar or element k of its global vector), f_ID,
   f_ID[k] (the same of a fix), v_name (an equal-style variable). Parsing,
   checking and reading, for fix sample/hold and fix print/values.

   Header-only, like style_error.h: a style that uses it stays its pair of
   files plus these headers for an upstream source build. Every message
   starts with `who`, the style and ID of the caller ("Fix sample/hold eng").
------------------------------------------------------------------------- */

#ifndef LMP_ROCKSHED_GLOBAL_VALUES_H
#define LMP_ROCKSHED_GLOBAL_VALUES_H

#include <cstdlib>
#include <cstring>
#include <string>

#include "compute.h"
#include "fix.h"
#include "input.h"
#include "lammps.h"
#include "modify.h"
#include "style_error.h"
#include "variable.h"

namespace LAMMPS_NS {

namespace GlobalValues {

enum Kind { COMPUTE, FIX, VARIABLE };

struct Value {
  Kind kind;
  std::string id;  // compute, fix or variable name
  int index;       // 0 = scalar, k = element k (1-based) of a global vector
  int which;       // index into modify->compute / modify->fix; -1 unknown
};

inline bool is_value(const char *a)
{
  return strncmp(a, "c_", 2) == 0 || strncmp(a, "f_", 2) == 0 || strncmp(a, "v_", 2) == 0;
}

inline Value parse(LAMMPS *lmp, const char *who, const char *a)
{
  Value v;
  if (strncmp(a, "c_", 2) == 0) v.kind = COMPUTE;
  else if (strncmp(a, "f_", 2) == 0) v.kind = FIX;
  else if (strncmp(a, "v_", 2) == 0) v.kind = VARIABLE;
  else style_fail(lmp, "%s: value '%s' must be c_ID, c_ID[k], f_ID, f_ID[k] or v_name", who, a);
  const char *name = a + 2;
  const char *br = strchr(name, '[');
  const size_t len = br ? static_cast<size_t>(br - name) : strlen(name);
  if (len == 0) style_fail(lmp, "%s: value '%s' has no ID after the prefix", who, a);
  v.index = 0;
  if (br) {
    if (v.kind == VARIABLE)
      style_fail(lmp, "%s: value '%s': a variable takes no index (v_name, equal-style)", who, a);
    char *e = NULL;
    const long k = strtol(br + 1, &e, 10);
    if (e == br + 1 || strcmp(e, "]") != 0 || k < 1)
      style_fail(lmp, "%s: value '%s': the index must be a whole number >= 1, as in c_ID[2]", who, a);
    v.index = static_cast<int>(k);
  }
  v.id.assign(name, len);
  v.which = -1;
  return v;
}

/* Finds the source of a value and checks that it gives what is asked.
   Variables are checked only when strict (at init()), since a deck may
   define them after the fix; read() looks them up by name again. A fix read
   must have its values current on every step. */
inline void resolve(LAMMPS *lmp, const char *who, const Fix *self, Value &v, bool strict)
{
  Modify *modify = lmp->modify;
  const char *id = v.id.c_str();
  if (v.kind == COMPUTE) {
    v.which = modify->find_compute(id);
    if (v.which < 0) style_fail(lmp, "%s: no compute with ID '%s'", who, id);
    Compute *c = modify->compute[v.which];
    if (v.index == 0 && !c->scalar_flag)
      style_fail(lmp, "%s: compute '%s' has no global scalar: give an element, c_%s[k]", who, id, id);
    if (v.index > 0 && (!c->vector_flag || v.index > c->size_vector))
      style_fail(lmp, "%s: compute '%s' has no element %d of a global vector (it has %d)", who, id, v.index,
                 c->vector_flag ? c->size_vector : 0);
  } else if (v.kind == FIX) {
    v.which = modify->find_fix(id);
    if (v.which < 0) style_fail(lmp, "%s: no fix with ID '%s'", who, id);
    Fix *f = modify->fix[v.which];
    if (f == self) style_fail(lmp, "%s: a value reads the fix itself", who);
    if (v.index == 0 && !f->scalar_flag)
      style_fail(lmp, "%s: fix '%s' has no global scalar: give an element, f_%s[k]", who, id, id);
    if (v.index > 0 && (!f->vector_flag || v.index > f->size_vector))
      style_fail(lmp, "%s: fix '%s' has no element %d of a global vector (it has %d)", who, id, v.index,
                 f->vector_flag ? f->size_vector : 0);
    if (f->global_freq != 1)
      style_fail(lmp, "%s: fix '%s' gives its global values every %d steps only; only fixes whose values are "
                 "current on every step are read", who, id, f->global_freq);
  } else if (strict) {
    v.which = lmp->input->variable->find(const_cast<char *>(id));
    if (v.which < 0) style_fail(lmp, "%s: no variable '%s'", who, id);
    if (!lmp->input->variable->equalstyle(v.which)) style_fail(lmp, "%s: variable '%s' is not equal-style", who, id);
  }
}

/* The value now. The caller brackets its reads with
   modify->clearstep_compute() and modify->addstep_compute(next step),
   as LIGGGHTS' own output commands do. */
inline double read(LAMMPS *lmp, const char *who, const Value &v)
{
  Modify *modify = lmp->modify;
  if (v.kind == COMPUTE) {
    Compute *c = modify->compute[v.which];
    if (v.index == 0) {
      if (!(c->invoked_flag & INVOKED_SCALAR)) {
        c->compute_scalar();
        c->invoked_flag |= INVOKED_SCALAR;
      }
      return c->scalar;
    }
    if (!(c->invoked_flag & INVOKED_VECTOR)) {
      c->compute_vector();
      c->invoked_flag |= INVOKED_VECTOR;
    }
    return c->vector[v.index - 1];
  }
  if (v.kind == FIX) {
    Fix *f = modify->fix[v.which];
    return v.index == 0 ? f->compute_scalar() : f->compute_vector(v.index - 1);
  }
  // by name at every read: LIGGGHTS moves a redefined variable to the end
  // of its list, so an index found before a redefinition between runs (the
  // drop deck redefines its loop variables) would read another one
  Variable *variable = lmp->input->variable;
  const int iv = variable->find(const_cast<char *>(v.id.c_str()));
  if (iv < 0 || !variable->equalstyle(iv))
    style_fail(lmp, "%s: variable '%s' is gone or no longer equal-style", who, v.id.c_str());
  return variable->compute_equal(iv);
}

}  // namespace GlobalValues

}  // namespace LAMMPS_NS

#endif
