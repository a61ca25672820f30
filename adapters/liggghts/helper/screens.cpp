// SPDX-License-Identifier: GPL-3.0-or-later
//
// The screen files: every rank's screen a line-buffered tee (fatal messages survive MPI_Abort),
// and a report at exit of the message with which LIGGGHTS ended the process.
#include "gipsy_helper.h"

namespace {

std::string g_screen;
bool g_armed = false;

// At exit: if LIGGGHTS ended the process (Error::all closes its screen file, then calls exit),
// print its message, which is otherwise only in the screen file, to stderr.
void exit_report() {
  if (!g_armed) return;
  FILE *f = std::fopen(g_screen.c_str(), "r");
  if (!f) return;
  std::string text;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
  std::fclose(f);
  const size_t i = text.rfind("ERROR");
  if (i == std::string::npos) return;
  std::fprintf(stderr, "gipsy-cosim: engine error: LIGGGHTS ended the process with a fatal error (screen file %s):\n%s\n",
               g_screen.c_str(), text.substr(i, 2000).c_str());
  std::fflush(stderr);
  // the exit code of gipsy_cosim.errors.EngineError (LIGGGHTS itself exits with 1, which is any
  // GipsyError's); _Exit from an exit handler ends at once (MPI is already finalized)
  std::_Exit(3);
}

}  // namespace

using namespace gipsy;

extern "C" {

// Arm (or disarm) the exit report for a screen file.
void gh_exit_report(const char *screen, int armed) {
  static bool registered = false;
  g_screen = screen;
  g_armed = armed != 0;
  if (!registered) {
    std::atexit(exit_report);
    registered = true;
  }
}

// Make fatal messages survive MPI_Abort and reach the user. Error::one prints to the rank's screen
// and aborts without flushing, and ranks other than 0 have no screen at all. So every rank's screen
// becomes a line-buffered "tee": lines go to the file at once (rank 0: its screen file; other
// ranks: `rank_screen`, which only warnings and errors reach), and Error::one's "ERROR on proc"
// lines also to stderr, followed by an MPI_Abort with exit code 3. (Error::all's message is
// reported at exit by exit_report, which also exits with 3.)
struct ScreenTee {
  FILE *file;
  bool owns;  // close the file with the tee (the rank file), or leave it open (LIGGGHTS' own)
};

ssize_t tee_write(void *cookie, const char *buf, size_t n) {
  ScreenTee *t = static_cast<ScreenTee *>(cookie);
  std::fwrite(buf, 1, n, t->file);
  std::fflush(t->file);
  if (memmem(buf, n, "ERROR on proc", 13)) {
    std::fputs("gipsy-cosim: engine error: ", stderr);
    std::fwrite(buf, 1, n, stderr);
    std::fflush(stderr);
    // Error::one calls MPI_Abort(world, 1) next, and 1 is any GipsyError's exit code: abort first
    // with EngineError's, 3, the code of every other LIGGGHTS fatal error (see exit_report)
    MPI_Abort(MPI_COMM_WORLD, 3);
  }
  return ssize_t(n);
}

int tee_close(void *cookie) {
  ScreenTee *t = static_cast<ScreenTee *>(cookie);
  if (t->owns) std::fclose(t->file); else std::fflush(t->file);
  delete t;
  return 0;
}

std::map<void *, FILE *> g_screen_original;  // rank 0: each instance's own screen, put back on close

int gh_line_buffer_screens(void *handle, const char *rank_screen) {
  LAMMPS *lmp = as_lmp(handle);
  int me = 0;
  MPI_Comm_rank(lmp->world, &me);
  ScreenTee *t = nullptr;
  if (me == 0) {
    if (!lmp->screen) return 0;
    std::fflush(lmp->screen);
    g_screen_original[handle] = lmp->screen;
    t = new ScreenTee{lmp->screen, false};
  } else {
    if (lmp->screen) return 0;
    FILE *f = std::fopen(rank_screen, "w");
    if (!f) return 1;
    t = new ScreenTee{f, true};
  }
  cookie_io_functions_t io = {nullptr, tee_write, nullptr, tee_close};
  FILE *tee = fopencookie(t, "w", io);
  if (!tee) {
    if (t->owns) std::fclose(t->file);
    delete t;
    return 1;
  }
  std::setvbuf(tee, nullptr, _IOLBF, 0);
  lmp->screen = tee;
  return 0;
}

// Before lammps_close: close the tee and give LIGGGHTS its own screen back (rank 0) or none.
void gh_close_screens(void *handle) {
  LAMMPS *lmp = as_lmp(handle);
  int me = 0;
  MPI_Comm_rank(lmp->world, &me);
  auto it = g_screen_original.find(handle);
  if (me == 0 && it == g_screen_original.end()) return;
  if (lmp->screen) std::fclose(lmp->screen);
  lmp->screen = me == 0 ? it->second : nullptr;
  if (me == 0) g_screen_original.erase(it);
}

}  // extern "C"
