#include "cairo_canvas.hpp"

#include <array>
#include <ostream>
#include <stdexcept>

#include "mesher/core/atomic_file.hpp"
#include "mesher/core/error.hpp"

namespace molmesh::report {

Color category_color(std::size_t index) {
  // Okabe and Ito's colour-blind-safe set, then darker variants.
  static constexpr std::array<Color, 8> colors{{{0.0, 0.447, 0.698},
                                                {0.902, 0.624, 0.0},
                                                {0.0, 0.620, 0.451},
                                                {0.800, 0.475, 0.655},
                                                {0.337, 0.706, 0.914},
                                                {0.835, 0.369, 0.0},
                                                {0.941, 0.894, 0.259},
                                                {0.5, 0.5, 0.5}}};
  const Color c = colors[index % colors.size()];
  const double shade = index / colors.size() % 2 == 0 ? 1.0 : 0.6;
  return {c.r * shade, c.g * shade, c.b * shade};
}

Canvas::Canvas(int width, int height)
    : width_(width), height_(height), surface_(cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height)),
      context_(cairo_create(surface_)) {
  if (cairo_surface_status(surface_) != CAIRO_STATUS_SUCCESS || cairo_status(context_) != CAIRO_STATUS_SUCCESS) {
    cairo_destroy(context_);
    cairo_surface_destroy(surface_);
    throw std::runtime_error("cairo cannot create a " + std::to_string(width) + "x" + std::to_string(height) +
                             " image");
  }
  set_color(background_color);
  cairo_paint(context_);
  cairo_select_font_face(context_, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
}

Canvas::~Canvas() {
  cairo_destroy(context_);
  cairo_surface_destroy(surface_);
}

void Canvas::set_color(const Color& color) const { cairo_set_source_rgb(context_, color.r, color.g, color.b); }

void Canvas::text(const std::string& text, double x, double y, double size, double horizontal, double vertical,
                  double angle) const {
  cairo_save(context_);
  cairo_set_font_size(context_, size);
  cairo_text_extents_t extents;
  cairo_text_extents(context_, text.c_str(), &extents);
  cairo_translate(context_, x, y);
  cairo_rotate(context_, angle);
  // Vertical placement by the font's cap height, so labels of different letters line up.
  const double cap_height = 0.72 * size;
  cairo_move_to(context_, -horizontal * extents.x_advance, (1.0 - vertical) * cap_height);
  cairo_show_text(context_, text.c_str());
  cairo_restore(context_);
}

namespace {

cairo_status_t write_to_stream(void* closure, const unsigned char* data, unsigned int length) {
  auto& out = *static_cast<std::ostream*>(closure);
  out.write(reinterpret_cast<const char*>(data), std::streamsize(length));
  return out ? CAIRO_STATUS_SUCCESS : CAIRO_STATUS_WRITE_ERROR;
}

}  // namespace

void Canvas::write_png(const std::string& path) const {
  cairo_surface_flush(surface_);
  write_file_atomically(path, [&](std::ostream& out) {
    const cairo_status_t status = cairo_surface_write_to_png_stream(surface_, write_to_stream, &out);
    if (status != CAIRO_STATUS_SUCCESS)
      throw InputError("cannot write " + path + ": " + cairo_status_to_string(status));
  });
}

}  // namespace molmesh::report
