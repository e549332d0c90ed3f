// goniocal-emulator: the rig firmware on a simulated table, reachable over a pty (and TCP).
#include "emulator_cli.h"

int main(int argc, char** argv) { return goniocal::sim::emulator_main(argc, argv); }
