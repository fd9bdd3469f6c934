// Version and build identity of splash.
//
// Version() is the project version from CMakeLists.txt; GitRevision() is the commit the
// binary was built from ("unknown" outside a git checkout, "<sha>-dirty" with local changes).
// Both are thread-safe and never fail.
#pragma once

namespace splash::core {

const char* Version();
const char* GitRevision();

}  // namespace splash::core
