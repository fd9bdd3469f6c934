// `splash synth`: renders a synthetic wind-tunnel PTV recording with exact ground truth
// (docs/formats/synth.md). Writes into `dir`:
//   - frames/frame_NNNNNN.png|tif: 8- or 16-bit frames; optionally frames.tif (multipage) and
//     frames.avi;
//   - truth.h5, truth.csv: one row per grain per frame in the image (MakeTruthTable's columns,
//     synth/synth_io.h);
//   - samples_truth.h5: the visible grains' true values in the samples format;
//   - calibration.toml: the camera calibration `splash track` reads (core/calibration_file.h).
// Every file is written atomically and carries provenance. Deterministic: the same options and
// seed give bit-identical frames and truth. Not thread-safe.
#pragma once

#include <filesystem>

#include "core/error.h"
#include "core/provenance.h"
#include "core/table.h"
#include "synth/scene_options.h"

namespace splash::synth {

struct SynthSummary {
  int frames = 0;
  size_t truth_rows = 0;
  size_t visible_rows = 0;   // in the image and in the sheet
  size_t gamma_samples = 0;  // visible rows with 8 < z/d < 18
  double truth_gamma = 0;    // -(g~/2) sum vz^3 / sum vz^2 over those rows, m^2/s^3
};

// Builds the truth table of the recording (no images): columns particle, frame, t, x, y, z,
// vx, vy, vz, d_p, x_px, y_px, brightness, in_sheet (units in docs/formats/synth.md).
core::Result<core::Table> SimulateTruth(const SceneOptions& o);

// gamma(13d +- 5d) of the truth table over visible rows (in_sheet, in the image).
double TruthGamma(const core::Table& truth, const SceneOptions& o, size_t* samples);

// Memory a RunSynth of `o` needs at most, bytes (grains, truth table, kept frames).
double SynthMemoryBytes(const SceneOptions& o);

// `show_progress`: a progress bar / log lines on stderr (off for --quiet and in tests).
// A folder that holds an earlier run (any of SynthOutputs(), synth/synth_io.h) is refused with
// kInvalidArgument, or with `overwrite` that run's files are removed first
// (core::PrepareOutputFolder). Nothing in the folder sees the disk before the options are validated
// and the memory the run needs (about 2 kB per grain in the domain) is checked against the
// machine's (core/memory.h).
core::Result<SynthSummary> RunSynth(const SceneOptions& o, const std::filesystem::path& dir,
                                    const core::Provenance& provenance, bool show_progress = false,
                                    bool overwrite = false);

}  // namespace splash::synth
