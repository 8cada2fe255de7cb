#pragma once
// reconstruct --bricks: the bricks run by the Python driver
// (python/holefill_distributed.py) on Dask distributed, a child process of
// this one.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "bricks/bricks.h"
#include "core/core.h"

namespace holefill::cli {

struct DaskOptions {
  std::string scheduler;  // tcp://HOST:PORT; empty = a local cluster
  int workers = 0;        // local cluster: worker processes, 0 = one per core
};

// What the bricks took: the merge's parts, per brick its seconds and
// worker, per worker its peak memory (MB).
struct BrickFigures {
  double plan_s = 0, run_s = 0, assemble_s = 0;  // bricks::BrickedResult's
  std::vector<double> seconds;
  std::vector<std::string> worker;
  std::map<std::string, double> worker_peak_mb;
};

// A RunBricks that runs the driver (python3 -m holefill_distributed
// run-bricks) and waits for it, passing its progress on as the stage
// "merge bricks". Errors come back as they were raised in the bricks
// (InputError naming the brick and the scan, ResourceError, ...); a driver
// that cannot be started or ends without saying why is an Error.
bricks::RunBricks dask_runner(const DaskOptions& options, BrickFigures& figures, ProgressFn progress);

// The worker processes a local cluster starts for `options`.
int local_workers(const DaskOptions& options);

}  // namespace holefill::cli
