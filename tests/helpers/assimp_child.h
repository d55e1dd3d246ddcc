// tests/helpers/assimp_child.h: assimp imports in a child process.
//
// assimp 5.2.5 crashes on one of the shared COLLADA files and could hang on
// another, so the conformance tests import in a forked child: a crash or a
// hang (60 s) fails that file, not the whole test program. The child runs
// `write` on the imported scene and writes lines of text to the pipe; the
// parent gets that text back to parse.
#pragma once

#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <functional>
#include <string>

namespace pb::testing {

struct ChildImport {
  std::string text;     // what `write` wrote, when the import worked
  std::string failure;  // assimp's error, or how the child died; "" on success
};

inline ChildImport ImportInChild(const std::string& path,
                                 const std::function<void(const aiScene&, FILE*)>& write) {
  ChildImport result;
  int fds[2];
  if (pipe(fds) != 0) {
    result.failure = "pipe() failed";
    return result;
  }
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    result.failure = "fork() failed";
    return result;
  }
  if (pid == 0) {
    close(fds[0]);
    alarm(60);
    FILE* out = fdopen(fds[1], "w");
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFile(path, 0);
    if (scene == nullptr || scene->mRootNode == nullptr) {
      std::fprintf(out, "E\t%s\n", importer.GetErrorString());
    } else {
      write(*scene, out);
    }
    std::fclose(out);
    _exit(0);
  }
  close(fds[1]);
  char buffer[4096];
  ssize_t got = 0;
  while ((got = read(fds[0], buffer, sizeof buffer)) > 0) {
    result.text.append(buffer, static_cast<size_t>(got));
  }
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFSIGNALED(status)) {
    result.failure = "assimp died of signal " + std::to_string(WTERMSIG(status));
  } else if (result.text.rfind("E\t", 0) == 0) {
    const size_t end = result.text.find('\n');
    result.failure = "assimp: " + result.text.substr(2, end == std::string::npos
                                                            ? std::string::npos
                                                            : end - 2);
  }
  if (!result.failure.empty()) result.text.clear();
  return result;
}

}  // namespace pb::testing
