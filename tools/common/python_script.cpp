#include "python_script.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#ifndef AXIS_SOURCE_DIR
#define AXIS_SOURCE_DIR "."
#endif

extern char** environ;

namespace tools_common {

std::string python_interpreter() {
  if (const char* env = std::getenv("AXIS_PYTHON")) return env;
  return std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
}

std::string script_path(const char* env_override, const std::string& relative_path) {
  if (const char* env = env_override ? std::getenv(env_override) : nullptr) return env;
  return std::string(AXIS_SOURCE_DIR) + "/" + relative_path;
}

int run_python_script(const char* tool, const std::string& script, const std::vector<std::string>& args) {
  std::vector<std::string> all{python_interpreter(), script};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(stdout);  // the script's output follows the tool's, in order
  pid_t pid = 0;
  int status = -1;
  if (posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ) == 0 && waitpid(pid, &status, 0) == pid &&
      WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    return 0;
  }
  std::string cmd;
  for (const auto& a : all) cmd += (cmd.empty() ? "" : " ") + a;
  std::fprintf(stderr, "%s: plotting failed (is python3-matplotlib installed?): %s\n", tool, cmd.c_str());
  return 1;
}

bool wants_help(int argc, char** argv, int first) {
  for (int i = first; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") return true;
  }
  return false;
}

}  // namespace tools_common
