// cli/cli.h: the `posebridge` command, callable in-process.
//
// Run() is main() without the process: tests call it with argument vectors
// and string streams. Errors go to `err` as one line, "posebridge CMD: ...",
// with a non-zero return (1: the work failed, 2: usage).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace pb::cli {

// argv excludes the program name: {"replay", "FILE", "--jsonl"}.
int Run(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err);

// Subcommands (each parses its own options; argv excludes the command).
int CmdSkeleton(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err);
int CmdDevices(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err);
int CmdReplay(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err);
int CmdRecord(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err);
int CmdCalibrate(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err);
int CmdCapture(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err);
int CmdSample(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err);
int CmdExport(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err);
int CmdImport(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err);
int CmdComplexity(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err);
int CmdIk(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err);
int CmdRender(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err);

class Args;
// cmd_touch.cc: `replay` of a touch recording, evemu (.evemu, .events,
// .event) or libinput record (.yml, .yaml), which CmdReplay hands over to.
bool IsTouchRecording(const std::string& path);
int ReplayTouch(const std::string& path, const Args& args, std::ostream& out, std::ostream& err);
// `posebridge replay evdev:/dev/input/eventN`: a live touchscreen.
int ReadEvdev(const std::string& uri, const Args& args, std::ostream& out, std::ostream& err);
// `posebridge record --device evdev:/dev/input/eventN -o F.evemu`.
int RecordEvdev(const std::string& uri, const Args& args, std::ostream& out, std::ostream& err);
// `posebridge replay tuio:...`: listens to a TUIO source (devices/tuio_listener.h).
int ListenTuio(const std::string& uri, const Args& args, std::ostream& out, std::ostream& err);

}  // namespace pb::cli
