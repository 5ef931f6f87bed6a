// The ROS package's node script (samples/ros/pss_bridge/scripts/pss_bridge), which rosrun and
// roslaunch start: the pss it runs is $PSS_BINARY, else the one on the PATH, else the one
// installed beside it, else the one of the build tree of its checkout; none of them is one
// clear line naming PSS_BINARY. Run in copies of the script in the layouts of an install and a
// checkout, with a stand-in pss that says which one it is.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bridge/processes.hpp"

namespace pss {
namespace {

namespace fs = std::filesystem;

const fs::path kScript = fs::path(PSS_SAMPLES_DIR) / "ros/pss_bridge/scripts/pss_bridge";

// an executable that prints its name and arguments
void stand_in(const fs::path& path, const std::string& name) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << "#!/bin/sh\necho \"" << name << " $*\"\n";
  fs::permissions(path, fs::perms::owner_all);
}

// the script copied to `dir`/`at`
fs::path script_in(const fs::path& dir, const std::string& at) {
  const fs::path copy = dir / at / "pss_bridge";
  fs::create_directories(copy.parent_path());
  fs::copy_file(kScript, copy, fs::copy_options::overwrite_existing);
  return copy;
}

class RosPackageScript : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::output_dir() / "ros_package" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  // runs `script` with `--server x` as rosrun would, PSS_BINARY as given (unset when empty),
  // a PATH of the system's own folders and `path_dir`; the exit status
  int run(const fs::path& script, const std::string& pss_binary = "",
          const fs::path& path_dir = {}) {
    std::vector<std::string> argv = {"env", "-u", "PSS_BINARY"};
    if (!pss_binary.empty()) argv.push_back("PSS_BINARY=" + pss_binary);
    argv.push_back("PATH=" + (path_dir.empty() ? "" : path_dir.string() + ":") + "/usr/bin:/bin");
    argv.push_back(script.string());
    argv.push_back("--server");
    argv.push_back("x");
    process_ = std::make_unique<test::Process>("script", argv);
    return process_->stop(0);  // (signal 0: only waits for it to end)
  }
  std::string out() const { return process_->out(); }
  std::string err() const { return process_->err(); }

  fs::path dir_;
  std::unique_ptr<test::Process> process_;
};

TEST_F(RosPackageScript, RunsThePssInstalledBesideIt) {
  // cmake --install: PREFIX/bin/pss and PREFIX/share/pss/samples/ros/pss_bridge/scripts/
  const fs::path script = script_in(dir_, "share/pss/samples/ros/pss_bridge/scripts");
  stand_in(dir_ / "bin/pss", "installed");
  EXPECT_EQ(run(script), 0) << err();
  EXPECT_EQ(out(), "installed bridge ros --server x\n");
}

TEST_F(RosPackageScript, RunsThePssBuiltInItsCheckout) {
  const fs::path script = script_in(dir_, "samples/ros/pss_bridge/scripts");
  stand_in(dir_ / "build/server/pss", "built");
  EXPECT_EQ(run(script), 0) << err();
  EXPECT_EQ(out(), "built bridge ros --server x\n");
}

TEST_F(RosPackageScript, ThePathComesBeforeAndPssBinaryBeforeAll) {
  const fs::path script = script_in(dir_, "share/pss/samples/ros/pss_bridge/scripts");
  stand_in(dir_ / "bin/pss", "installed");
  stand_in(dir_ / "on-path/pss", "on-path");
  stand_in(dir_ / "chosen/pss", "chosen");
  EXPECT_EQ(run(script, "", dir_ / "on-path"), 0) << err();
  EXPECT_EQ(out(), "on-path bridge ros --server x\n");
  EXPECT_EQ(run(script, (dir_ / "chosen/pss").string(), dir_ / "on-path"), 0) << err();
  EXPECT_EQ(out(), "chosen bridge ros --server x\n");
}

TEST_F(RosPackageScript, WithNoPssItSaysSoInOneLineNamingPssBinary) {
  const fs::path script = script_in(dir_, "a/b/c/d/e/f/scripts");
  EXPECT_NE(run(script), 0);
  EXPECT_EQ(out(), "");
  EXPECT_EQ(test::line_count(err()), 1) << err();
  EXPECT_NE(err().find("PSS_BINARY"), std::string::npos) << err();
  EXPECT_EQ(err().find("not found"), std::string::npos) << err();  // the shell's own words
}

}  // namespace
}  // namespace pss
