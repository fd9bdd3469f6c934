# Generates ${CMAKE_BINARY_DIR}/generated/core/git_revision.cc at every build, rewriting it
# only when the revision changes, so provenance always names the commit that was built.
set(SPLASH_GIT_REVISION_CC ${CMAKE_BINARY_DIR}/generated/core/git_revision.cc)
add_custom_target(splash_git_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${SPLASH_GIT_REVISION_CC}
          -P ${CMAKE_SOURCE_DIR}/cmake/WriteGitRevision.cmake
  BYPRODUCTS ${SPLASH_GIT_REVISION_CC}
  COMMENT "splash: recording git revision")
