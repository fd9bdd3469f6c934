#include "synth/synth_io.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/atomic_file.h"
#include "core/hdf5_file.h"
#include "core/output_folder.h"

namespace splash::synth {

const std::vector<std::string>& SynthOutputs() {
  static const std::vector<std::string> kOutputs = {
      "frames",           "truth.h5",   "truth.csv", "samples_truth.h5",
      "calibration.toml", "frames.tif", "frames.avi"};
  return kOutputs;
}

core::Status PrepareRecordingFolder(const std::filesystem::path& dir, bool overwrite) {
  core::OutputFolderOptions folder;
  folder.overwrite = overwrite;
  SPLASH_RETURN_IF_ERROR(core::PrepareOutputFolder(dir, SynthOutputs(), folder));
  std::error_code ec;
  std::filesystem::create_directories(dir / "frames", ec);
  if (ec) {
    return core::Fail(core::ErrorCode::kIo, "{}: cannot create output folder: {}", dir.string(),
                      ec.message());
  }
  return core::Ok();
}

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
          &t->AddColumn("in_sheet", "1", true).values,
          &t->AddColumn("snr", "1").values};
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
    c.snr->push_back(ims[i].snr);
  }
}

size_t CountVisible(const core::Table& truth) {
  size_t n = 0;
  for (double v : truth.Get("in_sheet").values) n += v != 0;
  return n;
}

core::SamplesFile VisibleSamples(const core::Table& truth, const core::CameraCalibration& cal,
                                 const std::vector<double>& mass_kg) {
  core::SamplesFile s;
  s.calibration = cal.ToSamplesCalibration();
  const auto& in_sheet = truth.Get("in_sheet").values;
  for (const char* name : {"particle", "frame", "t", "x", "z", "vx", "vz"}) {
    const core::Column& src = truth.Get(name);
    core::Column& dst = s.table.AddColumn(name, src.unit, src.integer);
    for (size_t i = 0; i < src.values.size(); ++i) {
      if (in_sheet[i] != 0) dst.values.push_back(src.values[i]);
    }
  }
  core::Column& mass = s.table.AddColumn("mass", "kg");
  for (size_t i = 0; i < mass_kg.size(); ++i) {
    if (in_sheet[i] != 0) mass.values.push_back(mass_kg[i]);
  }
  return s;
}

core::CameraCalibration CalibrationOf(const SceneOptions& o) {
  core::CameraCalibration c;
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

core::Status WriteFrameStacks(const std::filesystem::path& dir, const std::vector<cv::Mat>& frames,
                              const CameraOptions& camera) {
  if (camera.multipage_tiff) {
    SPLASH_RETURN_IF_ERROR(core::WriteAtomically(
        dir / "frames.tif", [&](const std::filesystem::path& tmp) -> core::Status {
          if (!cv::imwritemulti(tmp.string(), frames)) {
            return core::Fail(core::ErrorCode::kIo, "{}: cannot write multipage TIFF",
                              (dir / "frames.tif").string());
          }
          return core::Ok();
        }));
  }
  if (camera.video) {
    SPLASH_RETURN_IF_ERROR(core::WriteAtomically(
        dir / "frames.avi", [&](const std::filesystem::path& tmp) -> core::Status {
          cv::VideoWriter vw(tmp.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                             std::min(camera.frame_rate_hz, 1000.0),
                             cv::Size(camera.width_px, camera.height_px), false);
          if (!vw.isOpened()) {
            return core::Fail(core::ErrorCode::kIo, "{}: cannot open video writer",
                              (dir / "frames.avi").string());
          }
          for (const cv::Mat& m : frames) {
            cv::Mat m8;
            m.convertTo(m8, CV_8U, m.depth() == CV_16U ? 1.0 / 257 : 1.0);
            vw.write(m8);
          }
          return core::Ok();
        }));
  }
  return core::Ok();
}

namespace {
core::ProgressReporter::Options ProgressOptions(const std::string& label, bool show_progress) {
  core::ProgressReporter::Options po;
  po.label = label;
  po.enabled = show_progress;
  return po;
}
}  // namespace

FrameWriter::FrameWriter(const std::filesystem::path& dir, const CameraOptions& camera,
                         uint64_t frames, const std::string& label, bool show_progress)
    : dir_(dir),
      camera_(camera),
      ext_(camera.format == "tiff" ? ".tif" : ".png"),
      keep_(camera.multipage_tiff || camera.video),
      progress_(frames, ProgressOptions(label, show_progress)) {}

core::Status FrameWriter::Write(long frame, const cv::Mat& img) {
  SPLASH_RETURN_IF_ERROR(
      WriteImage(dir_ / "frames" / fmt::format("frame_{:06d}{}", frame, ext_), img));
  if (keep_) kept_.push_back(img);
  progress_.Add();
  return core::Ok();
}

core::Status FrameWriter::Finish() {
  progress_.Finish();
  return WriteFrameStacks(dir_, kept_, camera_);
}

core::Status WriteSynthRecord(const std::filesystem::path& dir, const core::Table& truth,
                              const core::SamplesFile& samples, const core::CameraCalibration& cal,
                              const std::vector<std::string>& header, double truth_gamma,
                              size_t gamma_samples, const std::vector<TruthScalar>& extra,
                              const core::Provenance& provenance) {
  std::vector<std::string> comments = provenance.ToCsvComments();
  comments.insert(comments.begin(), header.begin(), header.end());
  SPLASH_RETURN_IF_ERROR(core::WriteCsv(truth, dir / "truth.csv", comments));
  SPLASH_RETURN_IF_ERROR(core::WriteAtomically(
      dir / "truth.h5", [&](const std::filesystem::path& tmp) -> core::Status {
        auto f = core::H5File::Create(tmp);
        if (!f) return tl::unexpected(f.error());
        SPLASH_RETURN_IF_ERROR(f->root().SetAttribute("splash_format", "synth_truth"));
        SPLASH_RETURN_IF_ERROR(f->root().WriteTable("truth", truth));
        SPLASH_RETURN_IF_ERROR(f->root().WriteScalar("truth_gamma", truth_gamma, "m^2/s^3"));
        SPLASH_RETURN_IF_ERROR(
            f->root().SetAttribute("truth_gamma_samples", static_cast<int64_t>(gamma_samples)));
        for (const TruthScalar& s : extra) {
          SPLASH_RETURN_IF_ERROR(f->root().WriteScalar(s.name, s.value, s.unit));
        }
        SPLASH_RETURN_IF_ERROR(core::WriteProvenance(f->root(), provenance));
        return f->Close();
      }));
  SPLASH_RETURN_IF_ERROR(core::WriteSamplesHdf5(dir / "samples_truth.h5", samples, provenance));
  return core::WriteCalibrationFile(dir / "calibration.toml", cal,
                                    fmt::format("git_revision: {}\ncommand_line: {}",
                                                provenance.git_revision, provenance.command_line));
}

}  // namespace splash::synth
