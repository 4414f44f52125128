// cellmate/io/report_assets.hpp — the report's front end, compiled into the library.
//
// The build (CMakeLists.txt, "report front end") installs the npm packages pinned in
// cellmate/io/report_web/package-lock.json (three, uplot, esbuild) into the build tree, bundles
// report_web/src/report.js with them into one minified script, and embeds that script, the page template and
// the style sheet (cmake/embed.cpp). A build without npm embeds empty strings and `report_html()` says so.
#pragma once

#include <string_view>

namespace cellmate::io::report_assets {

std::string_view html_template() noexcept;  ///< report_web/template.html: {{TITLE}} {{CSS}} {{SCRIPT}} {{DATA}}
std::string_view style_css() noexcept;      ///< report_web/report.css + uPlot's uPlot.min.css
std::string_view bundle_js() noexcept;      ///< the bundled report.js (uPlot, three.js inside)

}  // namespace cellmate::io::report_assets
