// splash._splash: the C++ side of the Python module (python/splash/, docs/python.md).
//
// Nothing here computes: `run_cli` runs one splash subcommand in-process (tools/cli.h) with the
// words of the equivalent command line, the keyword arguments as TOML text (applied after any
// --config, validated as a config file is), and inputs in memory (frames as cv::Mat views of
// the caller's numpy arrays, not copied; detections copied into a table). The readers give
// tables and columns of the files the commands wrote. Every call holds one process-wide lock
// (the commands are not thread-safe) and releases the GIL while the command runs; progress and
// log lines come back through the callback and the returned lists.
#include <omp.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/spdlog.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <cstring>
#include <mutex>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "core/hdf5_file.h"
#include "core/progress.h"
#include "core/samples.h"
#include "core/table.h"
#include "core/version.h"
#include "tools/cli.h"
#include "tracking/frame_source.h"

namespace py = pybind11;

namespace splash::python {
namespace {

std::mutex& CallLock() {
  static std::mutex mu;
  return mu;
}

// Collects the log lines of one call (level, text).
class CaptureSink : public spdlog::sinks::base_sink<std::mutex> {
 public:
  std::vector<std::pair<std::string, std::string>> lines;

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    lines.emplace_back(std::string(spdlog::level::to_string_view(msg.level).data(),
                                   spdlog::level::to_string_view(msg.level).size()),
                       std::string(msg.payload.data(), msg.payload.size()));
  }
  void flush_() override {}
};

// A cv::Mat header over a numpy image: 2-D (H, W) or 3-D (H, W, C) with C in 1, 3, 4; uint8,
// uint16, float32 or float64; each row contiguous (rows may be strided: a crop or one image of a
// stack is a view). Not a copy: the array must outlive the Mat.
cv::Mat MatView(const py::array& a, const std::string& where) {
  if (a.ndim() != 2 && a.ndim() != 3) {
    throw py::value_error(where +
                          ": an image must be 2-D (height, width) or 3-D (height, width, "
                          "channels), got " +
                          std::to_string(a.ndim()) + "-D");
  }
  const int channels = a.ndim() == 3 ? static_cast<int>(a.shape(2)) : 1;
  if (channels != 1 && channels != 3 && channels != 4) {
    throw py::value_error(where + ": an image has 1, 3 or 4 channels, got " +
                          std::to_string(channels));
  }
  int depth = -1;
  const py::dtype dt = a.dtype();
  if (dt.is(py::dtype::of<uint8_t>())) depth = CV_8U;
  if (dt.is(py::dtype::of<uint16_t>())) depth = CV_16U;
  if (dt.is(py::dtype::of<float>())) depth = CV_32F;
  if (dt.is(py::dtype::of<double>())) depth = CV_64F;
  if (depth < 0) {
    throw py::type_error(where + ": pixel type " + dt.attr("name").cast<std::string>() +
                         " is not supported (uint8, uint16, float32, float64)");
  }
  const auto item = static_cast<py::ssize_t>(a.itemsize());
  const bool rows_contiguous =
      a.strides(1) == item * channels && (a.ndim() == 2 || a.strides(2) == item);
  if (!rows_contiguous || a.strides(0) < a.shape(1) * item * channels) {
    throw py::value_error(where + ": each image row must be contiguous (numpy.ascontiguousarray)");
  }
  return cv::Mat(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)),
                 CV_MAKETYPE(depth, channels), const_cast<void*>(a.data()),
                 static_cast<size_t>(a.strides(0)));
}

std::vector<cv::Mat> MatViews(const std::vector<py::array>& frames) {
  std::vector<cv::Mat> mats;
  mats.reserve(frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    mats.push_back(MatView(frames[i], "frame " + std::to_string(i)));
  }
  return mats;
}

// A table from columns (name -> 1-D array, copied as float64); integer and boolean dtypes become
// integer columns.
core::Table TableOf(const py::dict& columns, const std::string& where) {
  core::Table t;
  py::ssize_t rows = -1;
  for (const auto& [key, value] : columns) {
    const std::string name = py::str(key);
    const py::array raw = py::array::ensure(value);
    if (!raw || raw.ndim() != 1) {
      throw py::value_error(where + ": column '" + name + "' must be 1-D");
    }
    if (rows >= 0 && raw.shape(0) != rows) {
      throw py::value_error(where + ": column '" + name + "' has " + std::to_string(raw.shape(0)) +
                            " rows, the first column " + std::to_string(rows));
    }
    rows = raw.shape(0);
    const char kind = raw.dtype().kind();
    if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b') {
      throw py::type_error(where + ": column '" + name + "' is not numeric (dtype " +
                           raw.dtype().attr("name").cast<std::string>() + ")");
    }
    const auto values = py::array_t<double, py::array::c_style | py::array::forcecast>(raw);
    t.AddColumn(name, "", std::vector<double>(values.data(), values.data() + values.size()),
                kind != 'f');
  }
  return t;
}

py::dict RunCliPy(
    std::vector<std::string> args, std::string keyword_config,
    std::optional<std::vector<py::array>> frames, std::optional<py::dict> detections,
    std::optional<std::function<void(std::string, uint64_t, uint64_t, bool)>> progress) {
  std::vector<cv::Mat> mats;
  if (frames) mats = MatViews(*frames);
  std::optional<core::Table> dets;
  if (detections) dets = TableOf(*detections, "detections");

  // Waited for without the GIL: the call holding the lock needs it for its progress callback.
  std::unique_lock<std::mutex> lock(CallLock(), std::defer_lock);
  {
    py::gil_scoped_release release;
    lock.lock();
  }
  auto sink = std::make_shared<CaptureSink>();
  auto logger = std::make_shared<spdlog::logger>("splash-python", sink);
  logger->set_level(spdlog::level::info);
  auto saved_logger = spdlog::default_logger();
  spdlog::set_default_logger(logger);
  std::string progress_error;
  if (progress) {
    auto cb = *progress;
    core::SetProgressSink(
        [cb, &progress_error](const std::string& label, uint64_t done, uint64_t total, bool final) {
          py::gil_scoped_acquire gil;
          try {
            cb(label, done, total, final);
          } catch (const py::error_already_set& e) {
            if (progress_error.empty()) progress_error = e.what();
          }
        });
  }
  std::FILE* out = std::tmpfile();
  int rc = 1;
  std::string failure;
  {
    py::gil_scoped_release release;
    tools::CliCall call;
    call.args = std::move(args);
    call.args.insert(call.args.begin(), "splash");
    call.global.keyword_config = std::move(keyword_config);
    call.global.frames = frames ? &mats : nullptr;
    call.global.detections = dets ? &*dets : nullptr;
    call.out = out != nullptr ? out : stdout;
    call.init_logging = false;
    try {
      rc = tools::RunCli(std::move(call));
    } catch (const std::bad_alloc&) {
      failure = "out of memory: the request needs more memory than this machine has";
    } catch (const std::exception& e) {
      failure = std::string("unexpected error: ") + e.what();
    }
  }
  core::SetProgressSink(nullptr);
  spdlog::set_default_logger(saved_logger);
  std::string report;
  if (out != nullptr) {
    std::fflush(out);
    std::rewind(out);
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, out)) > 0) report.append(buf, n);
    std::fclose(out);
  }
  py::list log;
  for (const auto& [level, text] : sink->lines) log.append(py::make_tuple(level, text));
  if (!failure.empty()) log.append(py::make_tuple("error", failure));
  py::dict result;
  result["rc"] = rc;
  result["report"] = report;
  result["log"] = log;
  result["progress_error"] = progress_error;
  return result;
}

// A reader's error as a Python ValueError with the message the commands would print.
[[noreturn]] void Raise(const core::Error& e) { throw py::value_error(e.message); }

// A group of a file splash wrote ("" for the root, "a/b" nested), held open with its file;
// errors (a missing file or group) are raised.
class OpenedGroup {
 public:
  OpenedGroup(const std::string& path, const std::string& group) {
    auto f = core::H5File::Open(path);
    if (!f) Raise(f.error());
    file_.emplace(std::move(*f));
    if (!group.empty()) {
      auto g = file_->root().OpenGroup(group);
      if (!g) Raise(g.error());
      sub_.emplace(std::move(*g));
    }
  }
  const core::H5Group& get() { return sub_ ? *sub_ : file_->root(); }

 private:
  std::optional<core::H5File> file_;
  std::optional<core::H5Group> sub_;  // closed before the file
};

// A table the commands wrote (core::H5Group::ReadTable), as (column names in order, name ->
// array (int64 for integer columns, float64 else), name -> unit). `group` may be a path "a/b".
py::tuple ReadTablePy(const std::string& path, const std::string& group) {
  const size_t slash = group.rfind('/');
  OpenedGroup parent(path, slash == std::string::npos ? "" : group.substr(0, slash));
  auto t = parent.get().ReadTable(slash == std::string::npos ? group : group.substr(slash + 1));
  if (!t) Raise(t.error());
  py::list names;
  py::dict arrays, units;
  for (const core::Column& c : t->columns()) {
    names.append(c.name);
    units[py::str(c.name)] = c.unit;
    if (c.integer) {
      py::array_t<int64_t> a(static_cast<py::ssize_t>(c.values.size()));
      auto* p = a.mutable_data();
      for (size_t i = 0; i < c.values.size(); ++i) p[i] = static_cast<int64_t>(c.values[i]);
      arrays[py::str(c.name)] = a;
    } else {
      py::array_t<double> a(static_cast<py::ssize_t>(c.values.size()));
      std::copy(c.values.begin(), c.values.end(), a.mutable_data());
      arrays[py::str(c.name)] = a;
    }
  }
  return py::make_tuple(names, arrays, units);
}

// The 1-D numeric datasets of a group (name -> (float64 array, unit); datasets of other shapes
// and subgroups are left out) and the names of all its children.
py::tuple ReadGroupPy(const std::string& path, const std::string& group) {
  OpenedGroup g(path, group);
  auto children = g.get().Children();
  if (!children) Raise(children.error());
  py::dict columns;
  for (const std::string& name : *children) {
    std::string unit;
    bool integer = false;
    auto v = g.get().ReadColumn(name, &unit, &integer);
    if (!v) continue;  // a subgroup, or not 1-D
    py::array_t<double> a(static_cast<py::ssize_t>(v->size()));
    std::copy(v->begin(), v->end(), a.mutable_data());
    columns[py::str(name)] = py::make_tuple(a, unit);
  }
  return py::make_tuple(columns, *children);
}

// The string attribute `name` of `group` ("" for the root), or None when absent.
py::object ReadStringAttributePy(const std::string& path, const std::string& group,
                                 const std::string& name) {
  OpenedGroup g(path, group);
  if (!g.get().HasAttribute(name)) return py::none();
  auto s = g.get().GetStringAttribute(name);
  if (!s) return py::none();
  return py::str(*s);
}

// Writes a samples table (docs/formats/samples.md) for `splash gamma`: columns as TableOf takes
// them, the calibration's fields by name (unit_system, d, rho_p, rho_f, g, frame_rate), units by
// column (missing ones: the calibration's unit system's, core::SampleColumnUnit).
void WriteSamplesPy(const std::string& path, const py::dict& columns, const py::dict& calibration,
                    const py::dict& units) {
  core::SamplesFile s;
  s.table = TableOf(columns, path);
  for (const auto& [key, value] : calibration) {
    const std::string k = py::str(key);
    if (k == "unit_system") {
      s.calibration.unit_system = py::str(value);
    } else if (k == "d") {
      s.calibration.d = value.cast<double>();
    } else if (k == "rho_p") {
      s.calibration.rho_p = value.cast<double>();
    } else if (k == "rho_f") {
      s.calibration.rho_f = value.cast<double>();
    } else if (k == "g") {
      s.calibration.g = value.cast<double>();
    } else if (k == "frame_rate") {
      s.calibration.frame_rate = value.cast<double>();
    } else {
      throw py::value_error("calibration: unknown field '" + k +
                            "' (unit_system, d, rho_p, rho_f, g, frame_rate)");
    }
  }
  // Units: the DataFrame's own (attrs["units"]), else those of the calibration's unit system.
  for (const core::Column& c : s.table.columns()) {
    core::Column* col = s.table.Find(c.name);
    col->unit = units.contains(c.name) ? py::str(units[py::str(c.name)]).cast<std::string>()
                                       : core::SampleColumnUnit(c.name, s.calibration);
  }
  if (auto st = core::ValidateSamples(s.table, s.calibration, path); !st) Raise(st.error());
  if (auto st = core::WriteSamplesHdf5(path, s, core::Provenance::Current("splash (python)", ""));
      !st) {
    Raise(st.error());
  }
}

// The calibration of a samples file (.h5 or .csv) as a dict.
py::dict ReadSamplesCalibrationPy(const std::string& path) {
  auto s = core::ReadSamples(path);
  if (!s) Raise(s.error());
  py::dict d;
  d["unit_system"] = s->calibration.unit_system;
  d["d"] = s->calibration.d;
  d["rho_p"] = s->calibration.rho_p;
  d["rho_f"] = s->calibration.rho_f;
  d["g"] = s->calibration.g;
  d["frame_rate"] = s->calibration.frame_rate;
  return d;
}

// An image file as `splash track` reads it (cv::imread, unchanged depth), as a numpy array:
// (H, W) grey or (H, W, C) in RGB(A) order; uint8 or uint16 (or float32 for float TIFFs).
py::array ReadImagePy(const std::string& path) {
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    m.release();
  }
  if (m.empty()) throw py::value_error(path + ": unreadable or truncated image");
  if (m.channels() == 3) cv::cvtColor(m, m, cv::COLOR_BGR2RGB);
  if (m.channels() == 4) cv::cvtColor(m, m, cv::COLOR_BGRA2RGBA);
  std::vector<py::ssize_t> shape = {m.rows, m.cols};
  if (m.channels() > 1) shape.push_back(m.channels());
  const auto copy = [&](auto tag) {
    using T = decltype(tag);
    py::array_t<T> a(shape);
    for (int r = 0; r < m.rows; ++r) {
      std::memcpy(a.mutable_data() + static_cast<size_t>(r) * m.cols * m.channels(), m.ptr(r),
                  static_cast<size_t>(m.cols) * m.channels() * sizeof(T));
    }
    return py::array(a);
  };
  switch (m.depth()) {
    case CV_8U:
      return copy(uint8_t{});
    case CV_16U:
      return copy(uint16_t{});
    case CV_32F:
      return copy(float{});
    default:
      throw py::value_error(path + ": unsupported pixel type (8 or 16 bit, or float)");
  }
}

// For the tests: opens the frames as `splash track` does and returns the address of the image
// behind the first frame read (the array's own buffer when nothing was copied).
uintptr_t FirstFramePointer(const std::vector<py::array>& frames) {
  const std::vector<cv::Mat> mats = MatViews(frames);
  auto src = tracking::FrameInput::InMemory(&mats, "<array>").Open({});
  if (!src) Raise(src.error());
  cv::Mat frame;
  int index = 0;
  auto more = (*src)->Next(&frame, &index);
  if (!more) Raise(more.error());
  return reinterpret_cast<uintptr_t>((*src)->last_raw()->data);
}

}  // namespace
}  // namespace splash::python

PYBIND11_MODULE(_splash, m) {
  using namespace splash::python;
  m.doc() = "splash's C++ core: the subcommands in-process and the readers of their files";
  m.def("run_cli", &RunCliPy, py::arg("args"), py::arg("keyword_config") = "",
        py::arg("frames") = py::none(), py::arg("detections") = py::none(),
        py::arg("progress") = py::none(),
        "Runs `splash ARGS...` in-process; returns rc, report, log, progress_error.");
  m.def("config_keys", &splash::tools::ConfigKeys, py::arg("subcommand"),
        "The TOML keys a subcommand reads (its keyword arguments).");
  m.def("read_table", &ReadTablePy, py::arg("path"), py::arg("group"));
  m.def("read_group", &ReadGroupPy, py::arg("path"), py::arg("group"));
  m.def("read_string_attribute", &ReadStringAttributePy, py::arg("path"), py::arg("group"),
        py::arg("name"));
  m.def("write_samples", &WriteSamplesPy, py::arg("path"), py::arg("columns"),
        py::arg("calibration"), py::arg("units"));
  m.def("read_samples_calibration", &ReadSamplesCalibrationPy, py::arg("path"));
  m.def("read_image", &ReadImagePy, py::arg("path"));
  m.def(
      "_omp_max_threads", [] { return omp_get_max_threads(); },
      "For the tests: the OpenMP thread count a call would start from.");
  m.def("_first_frame_pointer", &FirstFramePointer, py::arg("frames"));
  m.attr("__version__") = splash::core::Version();
  m.attr("git_revision") = splash::core::GitRevision();
}
