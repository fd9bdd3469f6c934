// `splash track FRAMES --calib CALIB --output-dir DIR`: image sequence -> detections -> tracks
// -> calibrated samples (tracking/track_pipeline.h).
#include <omp.h>
#include <spdlog/spdlog.h>

#include <optional>

#include "core/atomic_file.h"
#include "core/calibration_file.h"
#include "core/hdf5_file.h"
#include "core/provenance.h"
#include "core/table.h"
#include "tools/command.h"
#include "tools/option_binder.h"
#include "tracking/track_evaluation.h"
#include "tracking/track_pipeline.h"
#include "tracking/trackpy_comparison.h"

namespace splash::tools {
namespace {

class TrackCommand : public Command {
 public:
  void Register(CLI::App* sub) override {
    binder_ = std::make_unique<OptionBinder>(sub);
    auto& o = o_;
    sub->add_option("frames", input_,
                    "folder of PNG/TIFF frames, 'dir/prefix*', a multipage TIFF or a video");
    sub->add_option("--detections", detections_,
                    "link these detections instead of detecting grains in frames: a CSV with "
                    "columns frame, x, y (trackpy's features; optional mass, streak_length, "
                    "streak_angle, weak) or a track.h5 (its /detections)");
    sub->add_option("--calib", calib_,
                    "calibration.toml (docs/formats/calibration.md); without it: pixel mode "
                    "(positions in px, velocities in px/frame, no heights, no samples)");
    sub->add_option("--config", config_, "TOML configuration file");
    sub->add_option("--truth", truth_,
                    "truth.h5 of a `splash synth` recording: also score the tracking against it "
                    "(link purity, completeness, velocity error) and print the scores");
    sub->add_option("--reference", reference_,
                    "trackpy's features with trajectory ids (CSV: frame, x, y, mass, particle) on "
                    "the same frames: also compare with them, print the figures and write "
                    "trackpy_comparison.json");
    sub->add_flag("--suggest", suggest_,
                  "look at a few frames, print a suggested spot size and threshold, and stop");
    binder_->Add("output_dir", "-o,--output-dir", &output_dir_, "output folder");
    binder_->Add("input.first", "--first", &o.input.first, "first frame index");
    binder_->Add("input.last", "--last", &o.input.last, "last frame index (-1: all)");
    binder_->Add("input.stride", "--stride", &o.input.stride, "use every n-th frame");
    binder_->Add("input.dark_particles", "--dark", &o.input.dark_particles,
                 "dark particles on a bright background");
    binder_->Add("input.channel", "--channel", &o.input.channel,
                 "colour channel, counted R = 0, G = 1, B = 2 (-1: grey)");
    binder_->Add("threads", "--threads", &threads_, "OpenMP threads (0: all cores)");
    binder_->Add("link.motion", "--motion", &o.motion,
                 "motion model: ballistic, constant-velocity, nearest (auto: ballistic with a "
                 "calibration, constant-velocity in pixel mode)");
    binder_->Add("background.mode", "--background", &o.background,
                 "background: median (temporal), bandpass (spatial, trackpy's), none (auto: "
                 "median with a calibration and enough frames, else bandpass)");
    binder_->Add("background.bandpass_px", "--bandpass-px", &o.bandpass_px,
                 "band-pass box half-width, px (0: the fit window's diameter)");
    binder_->Add("detect.streaks", "--streaks", &o.streaks,
                 "streak fitting: auto (where the first frames show streaks), on, off");
    binder_->Add("selection.per_frame", "--selection", &o.selection.per_frame,
                 "measure the run's selection by injecting this many synthetic grains per frame "
                 "into a second run (selection.h5; 0: off)");
    binder_->Add("selection.lifetime_frames", "", &o.selection.lifetime_frames,
                 "frames each injected grain stays in view");
    binder_->Add("selection.z_min_d", "", &o.selection.z_min_d,
                 "lowest mid-life height of injected grains, d above the bed line");
    binder_->Add("selection.z_max_d", "", &o.selection.z_max_d,
                 "highest mid-life height of injected grains, d above the bed line");
    binder_->Add("selection.velocity_margin", "", &o.selection.velocity_margin,
                 "the real samples' velocity box is widened by this fraction");
    binder_->Add("selection.flux_margin", "", &o.selection.flux_margin,
                 "the real samples' flux range is widened by this factor either way");
    binder_->Add("selection.match_px", "", &o.selection.match_px,
                 "an injected grain-frame is found with a sample this close, px");
    binder_->Add("selection.seed", "", &o.selection.seed, "seed of the injected grains");
    RegisterDetector();
    RegisterLinker();
    RegisterSamplesAndOutputs();
  }

  // Detection: the grain image, the background's window, and every detect.* option.
  void RegisterDetector() {
    auto& o = o_;
    binder_->Add("detect.grain_image", "--grain-image", &o.grain_image,
                 "one grain's image: gaussian, flat (large grains imaged as discs), auto (flat "
                 "where most strong round images fit a Gaussian poorly)");
    binder_->Add("detect.streak_noise_sigmas", "", &o.detect.streak_noise_sigmas,
                 "an image is elongated only beyond this many rms of the eccentricity noise alone "
                 "gives (0: the streak_ecc rule alone)");
    binder_->Add("input.skip_bad", "--skip-bad", &o.input.skip_bad,
                 "skip unreadable frames (counted) instead of failing");
    binder_->Add("background.window", "--bg-window", &o.background_window, "median window");
    binder_->Add("background.update", "", &o.background_update, "recompute every n frames");
    binder_->Add("detect.spot_sigma_px", "--spot-sigma", &o.detect.spot_sigma_px,
                 "expected spot sigma, px (0: measured from the first frames)");
    binder_->Add("detect.threshold_sigma", "--threshold", &o.detect.threshold_sigma,
                 "threshold in noise MADs");
    binder_->Add("detect.weak_threshold_sigma", "--weak-threshold", &o.detect.weak_threshold_sigma,
                 "weak detections (continue tracks, start none) above this many MADs (0: off)");
    binder_->Add("detect.radius_px", "--radius", &o.detect.radius_px,
                 "fit and mass window half-size, px (trackpy: diameter // 2; 0: auto)");
    binder_->Add("detect.separation_px", "--separation", &o.detect.separation_px,
                 "of maxima closer than this, px, keep the brightest (trackpy's separation; 0: "
                 "off)");
    binder_->Add("detect.gaussian_fit", "", &o.detect.gaussian_fit,
                 "least-squares fit of a Gaussian spot or streak (false: centroid and moments)");
    binder_->Add("detect.streak_ecc", "", &o.detect.streak_ecc,
                 "eccentricity above which an image is measured again as a possible streak (< 0: "
                 "from the first frames)");
    binder_->Add("detect.min_streak_sigmas", "", &o.detect.min_streak_sigmas,
                 "shortest streak, in spot sigmas");
    binder_->Add("detect.edge_margin_px", "--edge-margin", &o.detect.edge_margin_px,
                 "candidates this far from the frame edge, px (-1: the fit radius)");
    binder_->Add("detect.split_saddle", "", &o.detect.split_saddle,
                 "split touching grains whose saddle is below this fraction of the lower peak");
    binder_->Add("detect.split_streak_chi2", "", &o.detect.split_streak_chi2,
                 "try two streaks where a streak fit leaves more than this x the noise variance "
                 "per pixel");
    binder_->Add("detect.split_evidence", "", &o.detect.split_evidence,
                 "keep two streaks when they lower the residual by more than this x the noise "
                 "variance (0: never split streaks)");
    binder_->Add("detect.oriented_max_length_px", "--oriented", &o.detect.oriented_max_length_px,
                 "also find streaks up to this long, px, by their integrated signal (oriented "
                 "filters; 0: off)");
    binder_->Add("detect.oriented_angles", "", &o.detect.oriented_angles,
                 "orientations of the oriented filters over 180 degrees");
    binder_->Add("detect.candidates", "--candidates", &o.detect.candidates,
                 "where candidates come from: maxima (of the smoothed image above the "
                 "threshold), trackpy (exactly trackpy's locate features, refined by splash's "
                 "fits)");
    binder_->Add("detect.trackpy_diameter", "--trackpy-diameter", &o.detect.trackpy_diameter,
                 "candidates = trackpy: trackpy's diameter, odd px (0: the fit window)");
    binder_->Add("detect.trackpy_minmass", "--trackpy-minmass", &o.detect.trackpy_minmass,
                 "candidates = trackpy: trackpy's minmass, counts");
    binder_->Add("detect.trackpy_percentile", "", &o.detect.trackpy_percentile,
                 "candidates = trackpy: trackpy's percentile");
    binder_->Add("detect.min_mass", "--min-mass", &o.detect.min_mass,
                 "minimum mass, in the camera's counts (trackpy's minmass)");
    binder_->Add("detect.max_size_px", "", &o.detect.max_size_px,
                 "maximum size (per-axis width), px (0: max(6, 3 spot sigmas))");
  }

  // Linking and the velocity fits (link.*, velocity.*).
  void RegisterLinker() {
    auto& o = o_;
    binder_->Add("link.search_radius_px", "--search-radius", &o.link.search_radius_px,
                 "gate around the prediction, px");
    binder_->Add("link.new_track_radius_px", "--new-track-radius", &o.link.new_track_radius_px,
                 "gate for one-point tracks, px (0: 10 u* / (frame rate x pixel) with a "
                 "calibration's u_star, at least 25; else 25)");
    binder_->Add("link.gate_sigma", "", &o.link.gate_sigma,
                 "adaptive gate: this many rms prediction errors of the track (0: fixed gate)");
    binder_->Add("link.min_search_radius_px", "", &o.link.min_search_radius_px,
                 "smallest adaptive gate, px");
    binder_->Add("link.established_first", "", &o.link.established_first,
                 "assign tracks with >= 2 points before one-point tracks");
    binder_->Add("link.normalised_cost", "", &o.link.normalised_cost,
                 "assignment costs (distance / gate)^2 and 1 for no link (false: distance^2 and "
                 "gate^2)");
    binder_->Add("link.backward_sigma", "", &o.link.backward_sigma,
                 "forward-backward check: split links the backward prediction misses by more "
                 "than this many rms errors (0: off)");
    binder_->Add("link.streak_prior_rel", "", &o.link.streak_prior_rel,
                 "one-point tracks of a streak predict from its own length and angle, gate "
                 "search_radius_px + this x the displacement (0: off, the mean-flow prior)");
    binder_->Add("link.streak_prior_min_px", "", &o.link.streak_prior_min_px,
                 "shortest streak giving the streak prior, px");
    binder_->Add("link.max_gap", "--max-gap", &o.link.max_gap, "missing frames bridged");
    binder_->Add("link.stitch_max_gap", "", &o.link.stitch_max_gap,
                 "join an ended track to one started at most this many missing frames later "
                 "(-1: off)");
    binder_->Add("link.stitch_radius_px", "", &o.link.stitch_radius_px,
                 "stitching gate at one missing frame less, px");
    binder_->Add("link.stitch_radius_growth_px", "", &o.link.stitch_radius_growth_px,
                 "stitching gate growth per missing frame, px");
    binder_->Add("link.gap_radius_growth_px", "", &o.link.gap_radius_growth_px,
                 "gate growth per missing frame, px");
    binder_->Add("link.prior_dx_px", "", &o.link.prior_dx_px, "initial flow prior, px/frame");
    binder_->Add("velocity.short_track_points", "", &o.velocity.short_track_points,
                 "tracks shorter than this are fitted whole, linear in time with gravity as "
                 "their known acceleration (0: off)");
    binder_->Add("velocity.window", "--velocity-window", &o.velocity.window,
                 "points per quadratic fit");
    binder_->Add("velocity.end_window", "--velocity-end-window", &o.velocity.end_window,
                 "points per fit at the track ends, where the window is shifted");
  }

  // What gives samples (masks, track lengths, flags) and what is written.
  void RegisterSamplesAndOutputs() {
    auto& o = o_;
    binder_->Add("roi", "--roi", &o.roi,
                 "region of interest x0,y0,x1,y1, px (x1, y1 < 0: to the edge; \"\": all)");
    binder_->Add("bed_mask_px", "--bed-mask", &o.bed_mask_px,
                 "drop detections more than this many px below the bed line (< 0: off)");
    binder_->Add("min_track_length", "--min-length", &o.min_track_length,
                 "shortest track giving samples");
    binder_->Add("max_accel", "", &o.max_accel, "flag |a_z + g~| above this many g~");
    binder_->Add("end_points_dropped", "--drop-end-points", &o.end_points_dropped,
                 "first and last points of each track left out of /samples (0: none)");
    binder_->Add("max_residual_px", "--max-residual", &o.max_residual_px,
                 "flag samples whose fit residual exceeds this, px");
    binder_->Add("max_residual_rel", "", &o.max_residual_rel,
                 "... plus this fraction of the track's median streak length");
    binder_->Add("min_streak_track_length", "", &o.min_streak_track_length,
                 "tracks this long (and shorter than min_track_length) give samples where their "
                 "streaks confirm their motion (0: off)");
    binder_->Add("streak_confirm_px", "", &o.streak_confirm_px,
                 "streak-confirmed short tracks: length tolerance, px");
    binder_->Add(
        "streak_confirm_rel", "", &o.streak_confirm_rel,
        "streak-confirmed short tracks: length tolerance, fraction of the expected length");
    binder_->Add("streak_confirm_deg", "", &o.streak_confirm_deg,
                 "streak-confirmed short tracks: axis tolerance, degrees");
    binder_->Add("write_csv", "--csv", &o.write_csv, "also write CSV copies of the tables");
    binder_->Add("overwrite", "--overwrite", &o.overwrite,
                 "the output folder may hold an earlier run: remove its files first");
    binder_->Add("overlay_frames", "--overlay", &o.overlay_frames,
                 "draw detections on the first N frames");
    binder_->Add("overlay_video", "--overlay-video", &o.overlay_video,
                 "write the overlay as overlay.avi (MJPG, 25 frames/s) instead of PNG frames");
  }

  std::vector<std::string> ConfigKeys() const override { return binder_->Keys(); }

  int Run(const GlobalFlags& global) override {
    if (auto st = ApplyConfigs(binder_.get(), config_, global); !st) return ReportError(st.error());
    auto cal = ReadCalibration();
    if (!cal) return ReportError(cal.error());
    const bool link_only = !detections_.empty() || global.detections != nullptr;
    if (auto st = CheckInputs(global, cal->has_value(), link_only); !st) {
      return ReportError(st.error());
    }
    if (threads_ > 0) omp_set_num_threads(threads_);
    const tracking::FrameInput frames =
        global.frames != nullptr
            ? tracking::FrameInput::InMemory(global.frames, input_.empty() ? "<array>" : input_)
            : tracking::FrameInput(input_);
    if (suggest_) {
      auto sg = tracking::SuggestDetector(frames, o_, cal->has_value());
      if (!sg) return ReportError(sg.error());
      PrintSuggestion(*sg);
      return 0;
    }
    if (output_dir_.empty()) {
      return ReportError({core::ErrorCode::kInvalidArgument, "--output-dir is required"});
    }
    if (*cal) {
      for (const std::string& d : (*cal)->defaulted) spdlog::info("default used: {}", d);
    }
    core::Provenance prov = core::Provenance::Current(global.command_line, binder_->ResolvedToml());
    core::Result<tracking::TrackSummary> s;
    if (link_only) {
      const std::string name = global.detections != nullptr
                                   ? (detections_.empty() ? "<detections>" : detections_)
                                   : detections_;
      core::Result<core::Table> read = ReadDetections(global);
      if (!read) return ReportError(read.error());
      s = tracking::LinkDetections(*read, name, *cal, o_, output_dir_, prov, !global.quiet);
    } else {
      s = tracking::RunTracking(frames, *cal, o_, output_dir_, prov, !global.quiet);
    }
    if (!s) return ReportError(s.error());
    PrintSummary(*s);
    if (!reference_.empty()) {
      if (const int rc = CompareReference(); rc != 0) return rc;
    }
    if (!truth_.empty()) return Score(**cal);
    return 0;
  }

  // --calib's calibration (none without it); a bad file is a configuration error.
  core::Result<std::optional<core::CameraCalibration>> ReadCalibration() const {
    if (calib_.empty()) return std::optional<core::CameraCalibration>();
    auto c = core::ReadCalibrationFile(calib_);
    if (!c) {
      core::Error e = c.error();
      if (e.code == core::ErrorCode::kData) e.code = core::ErrorCode::kConfig;
      return tl::unexpected(e);
    }
    return std::optional<core::CameraCalibration>(*c);
  }

  // The options and inputs, and the files read after tracking (checked before it: no hour of
  // tracking lost to a typo); --reference is read here into reference_table_.
  core::Status CheckInputs(const GlobalFlags& global, bool calibrated, bool link_only) {
    if (!truth_.empty() && !calibrated) {
      return core::Fail(core::ErrorCode::kInvalidArgument, "--truth needs --calib");
    }
    SPLASH_RETURN_IF_ERROR(o_.Validate());
    if (link_only == (!input_.empty() || global.frames != nullptr)) {
      return core::Fail(core::ErrorCode::kInvalidArgument, "{}",
                        link_only ? "give FRAMES or --detections, not both"
                                  : "give FRAMES (a folder, pattern, TIFF or video) or "
                                    "--detections");
    }
    if (link_only && (suggest_ || !truth_.empty())) {
      return core::Fail(core::ErrorCode::kInvalidArgument,
                        "--suggest and --truth need frames, not --detections");
    }
    if (!truth_.empty()) {
      auto f = core::H5File::Open(truth_);
      if (!f) return tl::unexpected(f.error().WithContext("--truth"));
      if (!f->root().Has("truth")) {
        return core::Fail(core::ErrorCode::kData,
                          "--truth {}: no /truth table (the truth.h5 of a `splash synth` "
                          "recording)",
                          truth_);
      }
    }
    if (!reference_.empty()) {
      auto ref = core::ReadCsv(reference_);
      if (!ref) return tl::unexpected(ref.error().WithContext("--reference"));
      SPLASH_RETURN_IF_ERROR(tracking::CheckTrackpyTable(*ref, "--reference " + reference_));
      reference_table_ = std::move(*ref);  // compared after tracking
    }
    if (threads_ < 0) {
      return core::Fail(core::ErrorCode::kInvalidArgument, "--threads must be >= 0");
    }
    return core::Ok();
  }

  // --suggest's report.
  void PrintSuggestion(const tracking::DetectorSuggestion& sg) const {
    // (The polarity of the frames as the detector sees them: inverted with --dark.)
    const bool dark_look = sg.polarity < tracking::kWrongPolarity;
    const bool bright_look = sg.polarity > -tracking::kWrongPolarity;
    fmt::print(Out(),
               "looked at {} frames ({} background): noise {:.3g} (smoothed), {} detections at the "
               "suggestion, {:.0f} % of the strong ones streaks ({:.0f} % elongated beyond noise): "
               "{}\n"
               "grain images: {}\n"
               "polarity {:.2f}: {}\n"
               "suggested: --spot-sigma {:.2f} --threshold {:.1f}{}\n"
               "(config: [detect] spot_sigma_px = {:.2f}, threshold_sigma = {:.1f}, streak_ecc = "
               "{:.2f}, streaks = \"{}\")\n",
               sg.frames, sg.background, sg.noise, sg.detections, 100 * sg.streak_fraction,
               100 * sg.elongated_fraction,
               sg.streaks ? "streaked images (streak fits on)" : "round images (streak fits off)",
               sg.poor_round_fraction < 0
                   ? std::string("no round image fitted")
                   : fmt::format("{:.0f} % of the strong round ones fit a Gaussian spot poorly: {}",
                                 100 * sg.poor_round_fraction,
                                 sg.flat ? "flat-topped (--grain-image flat)"
                                         : "Gaussian (--grain-image gaussian)"),
               sg.polarity,
               dark_look
                   ? (o_.input.dark_particles
                          ? "with --dark these look like bright particles on a dark "
                            "background: drop --dark"
                          : "these look like dark particles on a bright background: use --dark")
                   : (bright_look ? (o_.input.dark_particles
                                         ? "dark particles on a bright background (--dark: right)"
                                         : "bright particles on a dark background")
                                  : "unclear (as many dark as bright outliers)"),
               sg.spot_sigma_px, sg.threshold_sigma, sg.streaks ? "" : " --streaks off",
               sg.spot_sigma_px, sg.threshold_sigma, sg.streak_ecc, sg.streaks ? "on" : "off");
  }

  // The run's report (the summary's counts and decisions).
  void PrintSummary(const tracking::TrackSummary& s) const {
    for (const std::string& w : s.warnings) spdlog::warn("{}", w);
    fmt::print(
        Out(),
        "{} frames ({} skipped), {} detections ({:.1f}/frame), {} tracks ({} of >= {} frames)\n"
        "{}: background {}, motion model {}, streak fits {} ({}); spot sigma {:.2f} px{}; "
        "grain image {} ({})\n",
        s.frames, s.skipped_frames, s.detections,
        s.frames > 0 ? static_cast<double>(s.detections) / s.frames : 0.0, s.tracks, s.tracks_kept,
        o_.min_track_length,
        s.pixel_mode ? "pixel mode (px, px/frame; no heights, no samples)" : "calibrated",
        s.background, s.motion, s.streaks ? "on" : "off", s.streaks_reason, s.spot_sigma_px,
        s.spot_sigma_estimated ? " (measured)" : "", s.flat_grains ? "flat" : "gaussian",
        s.grain_image_reason);
    if (!s.pixel_mode) {
      fmt::print(Out(),
                 "{} samples ({} flagged); bed line: row {:.2f} + {:.5f} x{}; median sigma_vz = "
                 "{:.3g} m/s\n",
                 s.samples, s.flagged, s.bed_row_px, s.bed_tilt,
                 s.bed_estimated ? " (estimated)" : "", s.median_sigma_vz);
    }
    fmt::print(Out(), "wrote {}/track.h5 and {}/summary.json\n", output_dir_, output_dir_);
  }

  // The --detections table: the caller's (in-process), a CSV, or a track.h5's /detections.
  core::Result<core::Table> ReadDetections(const GlobalFlags& global) const {
    if (global.detections != nullptr) return *global.detections;
    const std::string ext = std::filesystem::path(detections_).extension().string();
    if (ext == ".h5" || ext == ".hdf5") {
      auto f = core::H5File::Open(detections_);
      if (!f) return tl::unexpected(f.error().WithContext("--detections"));
      if (!f->root().Has("detections")) {
        return core::Fail(core::ErrorCode::kData,
                          "--detections {}: no /detections table (a track.h5 of `splash track`)",
                          detections_);
      }
      return f->root().ReadTable("detections");
    }
    auto t = core::ReadCsv(detections_);
    if (!t) return tl::unexpected(t.error().WithContext("--detections"));
    return t;
  }

  // Compares the written track.h5 with trackpy's output `reference_`
  // (tracking/trackpy_comparison.h).
  int CompareReference() const {
    auto out = core::H5File::Open(std::filesystem::path(output_dir_) / "track.h5");
    if (!out) return ReportError(out.error());
    auto dets = out->root().ReadTable("detections");
    if (!dets) return ReportError(dets.error());
    auto tracks = out->root().ReadTable("tracks");
    if (!tracks) return ReportError(tracks.error());
    auto c = tracking::CompareWithTrackpy(*dets, *tracks, *reference_table_);
    if (!c) {
      return ReportError({c.error().code, fmt::format("{}: {}", reference_, c.error().message)});
    }
    fmt::print(
        Out(),
        "against trackpy ({}): {:.1f} % of its features above its 20th mass percentile found "
        "within 1 px ({:.1f} % of all), {:.1f} % of splash's detections on one of its features, "
        "{:.3f} x its count per frame (worst frame {:.3f}); sub-pixel parts in [0.25, 0.75): "
        "{:.3f}; of its {} trajectories of >= 5 points {:.1f} % whole in one splash track "
        "({:.1f} % followed end to end), {:.2f} % of {} judged splash links in its "
        "trajectories\n",
        reference_, 100 * c->recall, 100 * c->recall_all, 100 * c->precision, c->count_ratio_mean,
        c->count_ratio_worst, c->subpixel_middle, c->trajectories, 100 * c->trajectories_whole,
        100 * c->trajectories_one_track, 100 * c->links_in_trackpy, c->links_judged);
    if (auto st = core::WriteTextAtomically(
            std::filesystem::path(output_dir_) / "trackpy_comparison.json", c->ToJson() + "\n");
        !st) {
      return ReportError(st.error());
    }
    return 0;
  }

  // Scores the written track.h5 against `truth_` (tracking/track_evaluation.h).
  int Score(const core::CameraCalibration& cal) const {
    const double d_m = cal.d_m;
    auto truth_file = core::H5File::Open(truth_);
    if (!truth_file) return ReportError(truth_file.error());
    auto truth = truth_file->root().ReadTable("truth");
    if (!truth) return ReportError(truth.error());
    auto out = core::H5File::Open(std::filesystem::path(output_dir_) / "track.h5");
    if (!out) return ReportError(out.error());
    auto tracks = out->root().ReadTable("tracks");
    if (!tracks) return ReportError(tracks.error());
    auto samples = out->root().ReadTable("samples");
    if (!samples) return ReportError(samples.error());
    // One matching of the track points to the truth for both scores.
    tracking::SelectionScoreOptions so;
    so.d_m = d_m;
    so.exposure_s = cal.exposure_s;
    so.pixel_size_m = cal.pixel_size_m;
    so.min_length = o_.min_track_length;
    const tracking::TrackPointMatches matches =
        tracking::MatchTrackPoints(*tracks, *samples, *truth, so.match_px, so.min_length);
    const tracking::TrackScore sc =
        tracking::ScoreTracking(*tracks, *samples, *truth, matches, 0.1, d_m);
    fmt::print(
        Out(),
        "against {}: link purity {:.2f} % ({:.2f} % >= 2 d above the bed); completeness of the "
        "in-sheet grain-frames {:.1f} %, of those with brightness >= 0.1 {:.1f} %, of those with "
        "ideal SNR >= {:.0f} {:.1f} %; vz rms error {:.2f} % of sd(vz) ({:.2f} % at 8-18 d)\n",
        truth_, 100 * sc.purity(), 100 * sc.purity_above_bed(), 100 * sc.completeness(),
        100 * sc.detectable_completeness(), tracking::TrackScore::kVisibleSnr,
        100 * sc.visible_completeness(), 100 * sc.vz_rms_error / std::max(sc.vz_sd, 1e-300),
        100 * sc.vz_rms_error_window / std::max(sc.vz_sd_window, 1e-300));
    // Where the window's grain-frames are lost (detection or linking), by direction and streak
    // length, and what that selection alone does to gamma.
    auto detections = out->root().ReadTable("detections");
    if (!detections) return ReportError(detections.error());
    auto sel = tracking::ScoreSelection(*detections, *tracks, *samples, *truth, &matches, so);
    if (!sel) return ReportError(sel.error());
    auto pct = [](double v) { return std::isfinite(v) ? fmt::format("{:.1f}", 100 * v) : "-"; };
    std::string streak;
    for (const tracking::SelectionClass& c : sel->by_streak) {
      if (c.n == 0) continue;
      streak += fmt::format(" {} {}/{} ({});", c.name, pct(c.detected_share()),
                            pct(c.sampled_share()), c.n);
    }
    const tracking::SelectionClass &up = sel->by_direction[0], &dn = sel->by_direction[1];
    fmt::print(Out(),
               "window 8-18 d, ideal SNR >= {:.0f} ({} grain-frames): detected {} % (rising {}, "
               "falling {}), sampled {} % (rising {}, falling {}); detected/sampled % by streak "
               "length:{} gamma of the selected true vz / all: detected {:.4f}, sampled {:.4f}\n",
               so.min_snr, sel->all.n, pct(sel->all.detected_share()), pct(up.detected_share()),
               pct(dn.detected_share()), pct(sel->all.sampled_share()), pct(up.sampled_share()),
               pct(dn.sampled_share()), streak, sel->gamma_ratio_detected,
               sel->gamma_ratio_sampled);
    if (auto st = core::WriteTextAtomically(std::filesystem::path(output_dir_) / "truth_score.json",
                                            tracking::ScoresJson(sc, *sel) + "\n");
        !st) {
      return ReportError(st.error());
    }
    return 0;
  }

 private:
  std::unique_ptr<OptionBinder> binder_;
  std::string input_, calib_, config_, output_dir_, truth_, reference_, detections_;
  std::optional<core::Table> reference_table_;  // --reference, read and checked before tracking
  bool suggest_ = false;
  int threads_ = 0;
  tracking::TrackOptions o_;
};

}  // namespace

std::unique_ptr<Command> MakeTrackCommand() { return std::make_unique<TrackCommand>(); }

}  // namespace splash::tools
