/* ----------------------------------------------------------------------
   One error path for the project's LIGGGHTS styles.

   Error::all in LIGGGHTS 3.8 builds its "special message" in a temporary
   std::string and prints the buffer after the string is destroyed, so about
   one error in five ends in a line of garbage. style_fail prints the
   formatted message itself on rank 0 (screen and log, as Error::all does),
   then stops through Error::done. Like Error::all, every rank must call it.
   style_warn formats a warning and prints it on rank 0 (Error::warning).

   Header-only, so that each style stays a drop-in pair of files plus this
   one for an upstream source build.
------------------------------------------------------------------------- */

#ifndef LMP_ROCKSHED_STYLE_ERROR_H
#define LMP_ROCKSHED_STYLE_ERROR_H

#include <cstdarg>
#include <cstdio>

#include "comm.h"
#include "error.h"
#include "lammps.h"

namespace LAMMPS_NS {

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
inline void style_fail(LAMMPS *lmp, const char *fmt, ...)
{
  char msg[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof(msg), fmt, ap);
  va_end(ap);
  if (lmp->comm->me == 0) {
    if (lmp->screen) fprintf(lmp->screen, "ERROR: %s\n", msg);
    if (lmp->logfile) fprintf(lmp->logfile, "ERROR: %s\n", msg);
  }
  lmp->error->done();
}

// The same with the source location, as Error::all prints it:
// style_fail(lmp, FLERR, "...", ...) ends the message with (file:line).
#if defined(__GNUC__)
__attribute__((format(printf, 4, 5)))
#endif
inline void style_fail(LAMMPS *lmp, const char *file, int line, const char *fmt, ...)
{
  char msg[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof(msg), fmt, ap);
  va_end(ap);
  const char *base = file;
  for (const char *c = file; *c; c++)
    if (*c == '/') base = c + 1;
  style_fail(lmp, "%s (%s:%d)", msg, base, line);
}

// Error::warning prints the buffer it is given and has no such problem.
#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
inline void style_warn(LAMMPS *lmp, const char *fmt, ...)
{
  if (lmp->comm->me != 0) return;
  char msg[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof(msg), fmt, ap);
  va_end(ap);
  lmp->error->warning(FLERR, msg);
}

}  // namespace LAMMPS_NS

#endif
