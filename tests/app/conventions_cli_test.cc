// The CLI conventions (issue 14): --version, the version in every report, --threads defaults,
// invalid values that list the valid ones, --report -, batch --help, and the progress line on
// a terminal.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/cli_runner.h"
#include "convexstitch/core/version.h"
#include "convexstitch/io/image_io.h"
#include "support/synthetic_panorama.h"

namespace convexstitch {
namespace {

namespace fs = std::filesystem;
using test::Contains;

// Two 480 x 360 synthetic views that overlap by 65 %: a small panorama that stitches.
constexpr int kViewWidth = 480;
constexpr int kViewHeight = 360;
constexpr double kPairOverlap = 0.65;

class ConventionsCliTest : public test::CliTest {
 protected:
  ConventionsCliTest() : CliTest("convexstitch_conventions_cli_test_") {}

  void WriteViews(const fs::path& folder, int seed) const {
    fs::create_directories(folder);
    const test::PlanarViews views =
        test::MakePlanarViews(2, kViewWidth, kViewHeight, kPairOverlap, seed);
    for (size_t i = 0; i < views.views.size(); ++i) {
      const SaveImageResult saved =
          SaveImage((folder / ("view" + std::to_string(i) + ".png")).string(), views.views[i]);
      ASSERT_TRUE(saved.ok()) << saved.message;
    }
  }

  // Runs `convexstitch ARGS` with stderr on a pseudo-terminal (isatty(stderr) is true) and
  // stdout to /dev/null; returns what the terminal received and sets *exit_code.
  std::string RunOnTerminal(const std::string& args, int* exit_code) const {
    int master = -1, slave = -1;
    if (::openpty(&master, &slave, nullptr, nullptr, nullptr) != 0) return "openpty failed";
    const std::string command = std::string(CONVEXSTITCH_CLI_PATH) + " " + args;
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::close(master);
      const int null_fd = ::open("/dev/null", O_RDWR);
      ::dup2(null_fd, 0);
      ::dup2(null_fd, 1);
      ::dup2(slave, 2);
      ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::close(slave);
    std::string received;
    char buffer[4096];
    for (;;) {
      const ssize_t n = ::read(master, buffer, sizeof(buffer));
      if (n <= 0) break;  // EIO once the child and its descendants closed the terminal.
      received.append(buffer, static_cast<size_t>(n));
    }
    ::close(master);
    int status = 0;
    ::waitpid(pid, &status, 0);
    *exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return received;
  }
};

TEST_F(ConventionsCliTest, VersionIsPrintedByTheProgramAndEveryCommand) {
  const std::string expected = "convexstitch " + FullVersion() + "\n";
  for (const std::string& args :
       {std::string("--version"), std::string("stitch --version"), std::string("batch --version"),
        std::string("compare --version"), std::string("match --version"),
        std::string("homography --version"), std::string("compose --version"),
        std::string("pto --version")}) {
    SCOPED_TRACE(args);
    const test::CliRun r = Run(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.out, expected);
  }
  EXPECT_TRUE(Contains(Run("stitch --help").out, "--version"));
}

TEST_F(ConventionsCliTest, InvalidChoicesListTheValidOnes) {
  WriteViews(in_, 41);
  const std::string base = "stitch " + in_.string() + " -o " + (out_ / "p.png").string();
  struct Case {
    std::string option, message;
  };
  for (const Case& c : std::vector<Case>{
           {"--blend multibnd", "--blend: 'multibnd' is not one of multiband, feather, none"},
           {"--seam best", "--seam: 'best' is not one of distance, graphcut"},
           {"--depth 12", "--depth: '12' is not one of auto, 8, 16, float"},
       }) {
    SCOPED_TRACE(c.option);
    const test::CliRun r = Run(base + " " + c.option);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_TRUE(Contains(r.err, c.message)) << r.err;
  }
  const test::CliRun r = Run(base + " --threads -1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(Contains(r.err, "--threads: must be >= 0")) << r.err;
}

TEST_F(ConventionsCliTest, ReportDashWritesTheReportToStdoutOnly) {
  WriteViews(in_, 42);
  const test::CliRun r =
      Run("stitch " + in_.string() + " -o " + (out_ / "p.png").string() + " --report -");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);  // Nothing else on stdout.
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["version"], FullVersion());
  EXPECT_EQ(j["panoramas"].size(), 1u);
  EXPECT_FALSE(fs::exists("-"));
  EXPECT_FALSE(fs::exists(out_ / "-"));
}

TEST_F(ConventionsCliTest, BatchHelpListsTheStitchOptionsAndHowThreadsCombine) {
  const test::CliRun r = Run("batch --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* option : {"--jobs", "--threads", "--blend", "--seam", "--model", "--projection",
                             "--memory-budget", "--depth", "--masks"}) {
    EXPECT_TRUE(Contains(r.out, option)) << option;
  }
  EXPECT_TRUE(Contains(r.out, "all cores")) << r.out;
}

TEST_F(ConventionsCliTest, ThreadsDefaultToAllCores) {
  const test::CliRun r = Run("stitch --help");
  EXPECT_TRUE(Contains(r.out, "default 0 = all cores")) << r.out;
}

TEST_F(ConventionsCliTest, TerminalShowsProgressWithinCompositingAndATimeLeft) {
  WriteViews(in_, 43);
  int code = -1;
  const std::string terminal =
      RunOnTerminal("stitch " + in_.string() + " -o " + (out_ / "p.png").string(), &code);
  ASSERT_EQ(code, 0) << terminal;
  EXPECT_TRUE(Contains(terminal, "\rcompose pass 1: row ")) << terminal;
  EXPECT_TRUE(Contains(terminal, "\rcompose pass 2: row ")) << terminal;
  EXPECT_TRUE(Contains(terminal, "\ralign planar: iteration ") ||
              Contains(terminal, "\ralign rotation: iteration "))
      << terminal;
  EXPECT_TRUE(Contains(terminal, " s left")) << terminal;
  EXPECT_TRUE(terminal.size() > 0 && terminal.back() == '\n') << "the line is ended";

  // Not a terminal: a line per stage, as before, and no progress within the stages.
  const test::CliRun r = Run("stitch " + in_.string() + " -o " + (out_ / "q.png").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(Contains(r.err, "\r")) << r.err;
  EXPECT_FALSE(Contains(r.err, "pass 1")) << r.err;
  EXPECT_FALSE(Contains(r.err, "iteration")) << r.err;
  EXPECT_TRUE(Contains(r.err, "convexstitch: compose 0/1")) << r.err;
  // --quiet: nothing on the terminal.
  EXPECT_EQ(RunOnTerminal(
                "stitch " + in_.string() + " -o " + (out_ / "r.png").string() + " --quiet", &code),
            "");
  EXPECT_EQ(code, 0);
  // The output does not depend on the progress.
  EXPECT_EQ(test::ReadFileBytes(out_ / "p.png"), test::ReadFileBytes(out_ / "q.png"));
}

}  // namespace
}  // namespace convexstitch
