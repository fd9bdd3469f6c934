#include "tracking/synth.h"

#include <spdlog/spdlog.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>

#include "core/atomic_file.h"
#include "core/hdf5_file.h"
#include "core/progress.h"
#include "core/samples.h"
#include "tracking/calibration_file.h"
#include "tracking/renderer.h"
#include "tracking/saltation_scene.h"

namespace splash::tracking {
namespace {

struct TruthColumns {
  std::vector<double>*particle, *frame, *t, *x, *y, *z, *vx, *vy, *vz, *d_p, *x_px, *y_px,
      *brightness, *in_sheet;
};

TruthColumns MakeTruthTable(core::Table* t) {
  return {&t->AddColumn("particle", "1", true).values,
          &t->AddColumn("frame", "frame", true).values,
          &t->AddColumn("t", "s").values,
          &t->AddColumn("x", "m").values,
          &t->AddColumn("y", "m").values,
          &t->AddColumn("z", "m").values,
          &t->AddColumn("vx", "m/s").values,
          &t->AddColumn("vy", "m/s").values,
          &t->AddColumn("vz", "m/s").values,
          &t->AddColumn("d_p", "m").values,
          &t->AddColumn("x_px", "px").values,
          &t->AddColumn("y_px", "px").values,
          &t->AddColumn("brightness", "full scale").values,
          &t->AddColumn("in_sheet", "1", true).values};
}

void AppendTruth(const TruthColumns& c, int frame, double t, const std::vector<Grain>& grains,
                 const std::vector<GrainImage>& ims) {
  for (size_t i = 0; i < grains.size(); ++i) {
    if (!ims[i].in_image) continue;
    const Grain& g = grains[i];
    c.particle->push_back(static_cast<double>(g.id));
    c.frame->push_back(frame);
    c.t->push_back(t);
    c.x->push_back(g.state.x);
    c.y->push_back(g.state.y);
    c.z->push_back(g.state.z);
    c.vx->push_back(g.state.vx);
    c.vy->push_back(g.state.vy);
    c.vz->push_back(g.state.vz);
    c.d_p->push_back(g.d_p);
    c.x_px->push_back(ims[i].x_px);
    c.y_px->push_back(ims[i].y_px);
    c.brightness->push_back(ims[i].brightness);
    c.in_sheet->push_back(ims[i].in_sheet ? 1 : 0);
  }
}

CameraCalibration CalibrationOf(const SceneOptions& o) {
  CameraCalibration c;
  c.pixel_size_m = o.camera.pixel_size_m;
  c.frame_rate_hz = o.camera.frame_rate_hz;
  c.exposure_s = o.camera.exposure_s;
  c.width_px = o.camera.width_px;
  c.height_px = o.camera.height_px;
  c.bed_row_px = o.camera.bed_row_px;
  c.bed_tilt = o.camera.bed_tilt;
  c.d_m = o.sand.d_m;
  c.rho_p = o.sand.rho_p;
  c.rho_f = o.sand.rho_f;
  c.g = o.sand.g;
  c.u_star = o.wind.u_star;
  return c;
}

core::Status WriteImage(const std::filesystem::path& path, const cv::Mat& img) {
  return core::WriteAtomically(path, [&](const std::filesystem::path& tmp) -> core::Status {
    try {
      if (!cv::imwrite(tmp.string(), img)) {
        return core::Fail(core::ErrorCode::kIo, "{}: cannot write image", path.string());
      }
    } catch (const cv::Exception& e) {
      return core::Fail(core::ErrorCode::kIo, "{}: {}", path.string(), e.what());
    }
    return core::Ok();
  });
}

// The visible rows in the samples format (core/samples.h).
core::SamplesFile TruthSamples(const core::Table& truth, const SceneOptions& o) {
  core::SamplesFile s;
  s.calibration = CalibrationOf(o).ToSamplesCalibration();
  const auto& in_sheet = truth.Get("in_sheet").values;
  for (const char* name : {"particle", "frame", "t", "x", "z", "vx", "vz"}) {
    const core::Column& src = truth.Get(name);
    core::Column& dst = s.table.AddColumn(name, src.unit, src.integer);
    for (size_t i = 0; i < src.values.size(); ++i) {
      if (in_sheet[i] != 0) dst.values.push_back(src.values[i]);
    }
  }
  core::Column& mass = s.table.AddColumn("mass", "kg");
  const auto& d_p = truth.Get("d_p").values;
  for (size_t i = 0; i < d_p.size(); ++i) {
    if (in_sheet[i] != 0) mass.values.push_back(o.sand.rho_p * M_PI * std::pow(d_p[i], 3) / 6);
  }
  return s;
}

}  // namespace

core::Result<core::Table> SimulateTruth(const SceneOptions& o) {
  SPLASH_RETURN_IF_ERROR(o.Validate());
  SaltationScene scene(o);
  Renderer renderer(o);
  core::Table truth;
  TruthColumns cols = MakeTruthTable(&truth);
  for (int f = 0; f < o.frames; ++f) {
    const double t = f / o.camera.frame_rate_hz;
    scene.AdvanceTo(t);
    AppendTruth(cols, f, t, scene.grains(), renderer.Project(scene.grains()));
  }
  return truth;
}

double TruthGamma(const core::Table& truth, const SceneOptions& o, size_t* samples) {
  const auto& z = truth.Get("z").values;
  const auto& vz = truth.Get("vz").values;
  const auto& in_sheet = truth.Get("in_sheet").values;
  double s2 = 0, s3 = 0;
  size_t n = 0;
  for (size_t i = 0; i < z.size(); ++i) {
    const double zd = z[i] / o.sand.d_m;
    if (in_sheet[i] == 0 || !(zd > 8 && zd < 18)) continue;
    s2 += vz[i] * vz[i];
    s3 += vz[i] * vz[i] * vz[i];
    ++n;
  }
  if (samples) *samples = n;
  return s2 > 0 ? -o.g_reduced() / 2 * s3 / s2 : NAN;
}

core::Result<SynthSummary> RunSynth(const SceneOptions& o, const std::filesystem::path& dir,
                                    const core::Provenance& provenance, bool show_progress) {
  SPLASH_RETURN_IF_ERROR(o.Validate());
  std::error_code ec;
  std::filesystem::create_directories(dir / "frames", ec);
  if (ec) {
    return core::Fail(core::ErrorCode::kIo, "{}: cannot create output folder: {}", dir.string(),
                      ec.message());
  }
  SaltationScene scene(o);
  Renderer renderer(o);
  core::Table truth;
  TruthColumns cols = MakeTruthTable(&truth);
  std::vector<cv::Mat> all_frames;
  const bool keep = o.camera.multipage_tiff || o.camera.video;
  const std::string ext = o.camera.format == "tiff" ? ".tif" : ".png";
  core::ProgressReporter::Options po;
  po.label = "synth frames";
  po.enabled = show_progress;
  core::ProgressReporter progress(o.frames, po);
  for (int f = 0; f < o.frames; ++f) {
    const double t = f / o.camera.frame_rate_hz;
    scene.AdvanceTo(t);
    AppendTruth(cols, f, t, scene.grains(), renderer.Project(scene.grains()));
    cv::Mat img = renderer.Finish(renderer.RenderSignal(scene.grains(), scene.model()), f);
    SPLASH_RETURN_IF_ERROR(WriteImage(dir / "frames" / fmt::format("frame_{:06d}{}", f, ext), img));
    if (keep) all_frames.push_back(img);
    progress.Add();
  }
  progress.Finish();
  if (o.camera.multipage_tiff) {
    SPLASH_RETURN_IF_ERROR(core::WriteAtomically(
        dir / "frames.tif", [&](const std::filesystem::path& tmp) -> core::Status {
          if (!cv::imwritemulti(tmp.string(), all_frames)) {
            return core::Fail(core::ErrorCode::kIo, "{}: cannot write multipage TIFF",
                              (dir / "frames.tif").string());
          }
          return core::Ok();
        }));
  }
  if (o.camera.video) {
    SPLASH_RETURN_IF_ERROR(core::WriteAtomically(
        dir / "frames.avi", [&](const std::filesystem::path& tmp) -> core::Status {
          cv::VideoWriter vw(tmp.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                             std::min(o.camera.frame_rate_hz, 1000.0),
                             cv::Size(o.camera.width_px, o.camera.height_px), false);
          if (!vw.isOpened()) {
            return core::Fail(core::ErrorCode::kIo, "{}: cannot open video writer",
                              (dir / "frames.avi").string());
          }
          for (const cv::Mat& m : all_frames) {
            cv::Mat m8;
            m.convertTo(m8, CV_8U, m.depth() == CV_16U ? 1.0 / 257 : 1.0);
            vw.write(m8);
          }
          return core::Ok();
        }));
  }
  SynthSummary summary;
  summary.frames = o.frames;
  summary.truth_rows = truth.num_rows();
  summary.truth_gamma = TruthGamma(truth, o, &summary.gamma_samples);
  for (double v : truth.Get("in_sheet").values) summary.visible_rows += v != 0;

  const CameraCalibration cal = CalibrationOf(o);
  std::vector<std::string> comments = provenance.ToCsvComments();
  comments.insert(comments.begin(),
                  fmt::format("splash synth truth (docs/formats/synth.md); truth gamma(13d +- 5d) "
                              "= {} m^2/s^3 over {} visible samples",
                              summary.truth_gamma, summary.gamma_samples));
  SPLASH_RETURN_IF_ERROR(core::WriteCsv(truth, dir / "truth.csv", comments));
  SPLASH_RETURN_IF_ERROR(core::WriteAtomically(
      dir / "truth.h5", [&](const std::filesystem::path& tmp) -> core::Status {
        auto f = core::H5File::Create(tmp);
        if (!f) return tl::unexpected(f.error());
        SPLASH_RETURN_IF_ERROR(f->root().SetAttribute("splash_format", "synth_truth"));
        SPLASH_RETURN_IF_ERROR(f->root().WriteTable("truth", truth));
        SPLASH_RETURN_IF_ERROR(
            f->root().WriteScalar("truth_gamma", summary.truth_gamma, "m^2/s^3"));
        SPLASH_RETURN_IF_ERROR(f->root().SetAttribute("truth_gamma_samples",
                                                      static_cast<int64_t>(summary.gamma_samples)));
        SPLASH_RETURN_IF_ERROR(core::WriteProvenance(f->root(), provenance));
        return f->Close();
      }));
  SPLASH_RETURN_IF_ERROR(
      core::WriteSamplesHdf5(dir / "samples_truth.h5", TruthSamples(truth, o), provenance));
  SPLASH_RETURN_IF_ERROR(
      WriteCalibrationFile(dir / "calibration.toml", cal,
                           fmt::format("git_revision: {}\ncommand_line: {}",
                                       provenance.git_revision, provenance.command_line)));
  return summary;
}

}  // namespace splash::tracking
