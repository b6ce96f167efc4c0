#pragma once
// What the report images share, for this library's sources only (it includes cairo): a canvas
// that owns an image surface and its drawing context, text placement, and the
// atomic PNG writer.

#include <cairo.h>

#include <string>

#include "report/color.hpp"

namespace molmesh::report {

class Canvas {
 public:
  // A white RGB image of width × height pixels. Throws std::runtime_error if cairo cannot make it.
  Canvas(int width, int height);
  ~Canvas();
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;

  cairo_t* context() const { return context_; }
  cairo_surface_t* surface() const { return surface_; }
  int width() const { return width_; }
  int height() const { return height_; }

  void set_color(const Color& color) const;
  // Text with its anchor at (x, y): horizontal 0 left, 0.5 centre, 1 right; vertical the same
  // from the top. Rotated by `angle` radians about the anchor.
  void text(const std::string& text, double x, double y, double size, double horizontal = 0.0,
            double vertical = 0.0, double angle = 0.0) const;
  // Writes the image to `path` atomically (mesher/core/atomic_file.hpp).
  void write_png(const std::string& path) const;

 private:
  int width_, height_;
  cairo_surface_t* surface_;
  cairo_t* context_;
};

}  // namespace molmesh::report
