/* liggghts-pfc: the stock LIGGGHTS 3.8 executable plus this project's styles.

   This file mirrors LIGGGHTS' own src/main.cpp (same signal handling, same
   command-line parsing by the LAMMPS constructor, same input loop), so that a
   deck that does not use our styles behaves exactly as under /usr/bin/liggghts.
   The only addition is one call that registers our styles between the creation
   of the LAMMPS instance and the reading of the input. */

#include <mpi.h>
#include <signal.h>
#include <string.h>

#include "input.h"
#include "lammps.h"
#include "signal_handling.h"

#include "register_styles.h"

using namespace LAMMPS_NS;

int main(int argc, char **argv)
{
  // LIGGGHTS turns SIGINT/SIGTERM into a clean stop at the end of a step and
  // SIGUSR1 into a restart request; keep that behaviour for our users.
  struct sigaction int_action, usr1_action;
  memset(&int_action, 0, sizeof(struct sigaction));
  memset(&usr1_action, 0, sizeof(struct sigaction));
  int_action.sa_handler = SignalHandler::int_handler;
  sigaction(SIGINT, &int_action, NULL);
  sigaction(SIGTERM, &int_action, NULL);
  usr1_action.sa_handler = SignalHandler::usr1_handler;
  sigaction(SIGUSR1, &usr1_action, NULL);

  MPI_Init(&argc, &argv);

  LAMMPS *lammps = new LAMMPS(argc, argv, MPI_COMM_WORLD);
  rockshed::register_styles(lammps);
  lammps->input->file();
  delete lammps;

  MPI_Finalize();
  return 0;
}
