// The motion viewer: one self-contained HTML page (inline script and data, no network access)
// that draws skeletons in 3D from any side (drag to orbit, wheel to zoom), with play/pause, a
// frame slider, speed, and a timeline of the style labels per frame. Several clips play side by
// side.
#pragma once

#include <string>
#include <vector>

#include "crbm/export.hpp"
#include "crbm/motion/bvh.hpp"

namespace crbm {

struct ViewerClip {
  std::string name;
  Motion motion;
  std::vector<std::string> styles;  ///< label names (may be empty)
  std::vector<float> labels;        ///< frames x styles.size() weights per frame (may be empty)
};

/// The page for `clips` (world joint positions are computed here).
CRBM_API std::string viewer_html(const std::vector<ViewerClip>& clips, const std::string& title);
/// Writes the page atomically.
CRBM_API void write_viewer(const std::string& path, const std::vector<ViewerClip>& clips,
                           const std::string& title);

}  // namespace crbm
