#pragma once
// The version `holefill --version` prints: the project's version from CMake
// and, when built from a git checkout, the commit (cmake/version.cmake).

namespace holefill::cli {
const char* version_text();
}  // namespace holefill::cli
