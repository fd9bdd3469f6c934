// The comparison's report pages: report.md (Markdown, figures as relative links) and report.html
// (the same content with the tables converted and the figures embedded as data URIs, so the one
// file can be mailed or archived). Written by WriteComparison after the figures exist.
//
// Conventions: numbers print with 4 significant digits (Theta/Theta_t and sigma_vz with 3);
// a non-finite value prints as "n/a". A figure the HTML page cannot read is left out of it (the
// Markdown keeps the link). Failure: a file that cannot be written gives kIo naming it; nothing
// half-written is left (core::WriteTextAtomically).
#pragma once

#include <filesystem>
#include <string>

#include "compare/comparison.h"
#include "core/error.h"
#include "core/provenance.h"

namespace splash::compare {

// Writes dir/report.md and dir/report.html for `c`.
core::Status WriteComparisonReport(const std::filesystem::path& dir, const std::string& title,
                                   const Comparison& c, const core::Provenance& provenance);

// A Markdown pipe table (header row, "|---" rule, rows) as an HTML <table>; lines outside the
// table become paragraphs; "**" emphasis marks are dropped; <, > and & are escaped.
std::string MarkdownTableToHtml(const std::string& markdown);

// Standard base64 (RFC 4648, with '=' padding) of a byte string.
std::string Base64(const std::string& bytes);

}  // namespace splash::compare
