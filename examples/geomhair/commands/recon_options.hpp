#pragma once
// The options `geomhair reconstruct` and `geomhair demo` share, and the reconstruction the demo
// runs. Only declarations: the pipeline is defined and compiled once, in reconstruct.cpp (it
// takes most of the driver's compile time), and this header stays light for demo.cpp.

#include <string>

#include <geomhair/core/json.hpp>
#include <geomhair/core/progress.hpp>
#include <geomhair/mesh/mesh_arrays.hpp>
#include <geomhair/strands/strand_set.hpp>

#include "cli.hpp"

namespace recon_cli {

/// Declares the reconstruction options (both commands).
void declare_options(geomhair_cli::arguments& args);

/// Checks the reconstruction options (usage_error on a bad one) without running anything.
bool check_options(const geomhair_cli::arguments& args);

struct run_outcome {
  geomhair::strand_set strands;
  bool stopped = false;  ///< --stop-after was reached (no outputs)
};

/// The demo's reconstruction: geomhair::run_reconstruction of `scan` (and `scalp` when not null)
/// into `out` with the parsed options, where the demo's smaller defaults (tiny with `quick`)
/// replace reconstruct's for the options not given unless --reconstruct-defaults is; `settings`
/// are recorded in the report. Prints the run's summary (counts, warnings, output files).
run_outcome run_demo_reconstruction(const geomhair_cli::arguments& args, const geomhair::mesh_arrays& scan,
                                    const geomhair::mesh_arrays* scalp, const std::string& out, bool quick,
                                    const geomhair::json& settings, const geomhair::progress_callback& progress);

/// Writes strands to `path` (format from the extension; strand_io.hpp).
void write_strands(const std::string& path, const geomhair::strand_set& strands);

/// Writes a preview picture (front, side, back) of strands on a head mesh, size² pixels per view.
void write_preview(const std::string& path, const geomhair::strand_set& strands, const geomhair::mesh_arrays& head,
                   int size);

}  // namespace recon_cli
