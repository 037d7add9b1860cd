#pragma once
// vcnav-cli subcommands (DESIGN.md sec. 6). Each lives in its own cmd_<name>.cpp, receives the
// arguments after the subcommand name and returns the exit code. They throw InputError (exit 2)
// for bad input or arguments; main() turns exceptions into one stderr line.
#include <string>
#include <vector>

namespace vcnav::cli {

using ArgList = std::vector<std::string>;

int cmdInfo(const ArgList& args);
int cmdConvert(const ArgList& args);
int cmdPhantom(const ArgList& args);
int cmdPreprocess(const ArgList& args);
int cmdFly(const ArgList& args);
int cmdRender(const ArgList& args);
int cmdBench(const ArgList& args);

} // namespace vcnav::cli
