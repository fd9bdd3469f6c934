// `splash info`: prints the version, git revision and the versions of the libraries splash was
// built against, as text or JSON (--json). Useful in bug reports and for provenance checks.
#include <H5public.h>
#include <ceres/version.h>
#include <gsl/gsl_version.h>
#include <spdlog/version.h>
#include <Eigen/Core>
#include <opencv2/core/version.hpp>

#include <nlohmann/json.hpp>

#include "core/version.h"
#include "tools/command.h"
#include "tools/option_binder.h"

namespace splash::tools {
namespace {

class InfoCommand : public Command {
 public:
  void Register(CLI::App* sub) override {
    binder_ = std::make_unique<OptionBinder>(sub);
    sub->add_option("--config", config_, "TOML configuration file");
    binder_->Add("json", "--json", &json_, "print as JSON");
  }
  int Run(const GlobalFlags& global) override {
    if (auto st = ApplyConfigs(binder_.get(), config_, global); !st) return ReportError(st.error());
    nlohmann::json j;
    j["version"] = core::Version();
    j["git_revision"] = core::GitRevision();
    j["libraries"] = {
        {"hdf5", fmt::format("{}.{}.{}", H5_VERS_MAJOR, H5_VERS_MINOR, H5_VERS_RELEASE)},
        {"gsl", GSL_VERSION},
        {"opencv", CV_VERSION},
        {"ceres", CERES_VERSION_STRING},
        {"eigen",
         fmt::format("{}.{}.{}", EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION)},
        {"spdlog", fmt::format("{}.{}.{}", SPDLOG_VER_MAJOR, SPDLOG_VER_MINOR, SPDLOG_VER_PATCH)},
        {"cli11", CLI11_VERSION},
    };
#ifdef _OPENMP
    j["openmp"] = _OPENMP;
#endif
    if (json_) {
      fmt::print(Out(), "{}\n", j.dump(2));
    } else {
      fmt::print(Out(), "splash {} (git {})\n", core::Version(), core::GitRevision());
      for (auto& [k, v] : j["libraries"].items())
        fmt::print(Out(), "  {:8} {}\n", k, v.get<std::string>());
    }
    return 0;
  }

 private:
  std::unique_ptr<OptionBinder> binder_;
  std::string config_;
  bool json_ = false;
};

}  // namespace

std::unique_ptr<Command> MakeInfoCommand() { return std::make_unique<InfoCommand>(); }

}  // namespace splash::tools
