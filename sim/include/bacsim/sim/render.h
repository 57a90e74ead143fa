// OSMesa off-screen renderer of one MuJoCo camera (llvmpipe, no GPU). One GL context per Renderer;
// a Renderer is used by one thread at a time (several Renderers may live in one thread).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "bacsim/sim/pixel_rect.h"

typedef struct mjModel_ mjModel;
typedef struct mjData_ mjData;

namespace bacsim::sim {

class Renderer {
 public:
  // Renders camera `camera_name` of m at width_px x height_px. The size must fit the model's
  // off-screen buffer (<visual><global offwidth offheight/>). Sets LP_NUM_THREADS=0 (rasterised in
  // the calling thread) unless the environment already sets it; the Renderers of one process take
  // turns on llvmpipe's one screen (render.cc). Throws naming the camera or the size.
  // lights = false renders emission only: the tag screen is self-luminous, and lights on top of
  // its emission clip white and bias the tag edges (render.cc).
  Renderer(const mjModel* m, const std::string& camera_name, int width_px, int height_px, bool lights = false);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders the state d and writes the grey image (luma of the RGB render), top row first,
  // width_px * height_px bytes, to grey. With a region (clipped to the image) only its pixels are
  // read back and converted, the same values as in the whole image; the others are set to 0.
  void RenderGrey(const mjData* d, uint8_t* grey, const PixelRect* region = nullptr);

  // The two halves of RenderGrey, for benchmarks: Draw queues the scene (mjv_updateScene,
  // mjr_render); Read waits for llvmpipe and reads the pixels back (most of the time is here).
  void Draw(const mjData* d);
  void Read(uint8_t* grey, const PixelRect* region = nullptr);

  // Minification of the model's 2D textures: trilinear over mipmaps (on, MuJoCo's choice and the
  // default) or bilinear on the full-resolution texture (off). A pixel where the texture is
  // magnified (at most one texel per pixel step, level of detail <= 0) is filtered by the
  // magnification filter, bilinear, either way: off gives the same pixels there, and llvmpipe
  // then skips the level-of-detail computation (a third of the rasterising time here). Off where
  // a texture is minified aliases it. Kept until changed.
  void SetMipmapping(bool on);
  bool mipmapping() const { return mipmapping_; }

  // Depth buffer only where it can change a pixel (on, the default): a frame in which at most one
  // geom reaches in front of the camera and that geom is a box, sphere or ellipsoid drawn with
  // back faces culled (the screen alone; the rig's plate is behind the camera) is rendered
  // without MuJoCo's depth-stencil attachment. The same pixels (its front faces cover each pixel
  // once), and llvmpipe neither clears nor tests depth. Off: always with it. Never with lights
  // (shadows and reflections use depth and stencil).
  void SetSkipUnneededDepth(bool on) { skip_unneeded_depth_ = on; }
  // Frames drawn without the depth buffer so far.
  uint64_t frames_without_depth() const { return frames_without_depth_; }

  // Re-uploads texture tex_id of the model after its pixels were changed in memory.
  void UploadTexture(int tex_id);

  int width_px() const { return width_px_; }
  int height_px() const { return height_px_; }
  int camera_id() const { return camera_id_; }

 private:
  struct Gl;  // OSMesa context and MuJoCo's scene, camera, options and GL context
  void MakeCurrent();
  // Attaches or detaches the depth-stencil buffer of MuJoCo's off-screen framebuffer.
  void UseDepth(bool on);

  const mjModel* m_;
  int camera_id_ = -1;
  int width_px_ = 0;
  int height_px_ = 0;
  bool lights_ = false;
  bool mipmapping_ = true;
  bool skip_unneeded_depth_ = true;
  bool depth_attached_ = true;
  uint64_t frames_without_depth_ = 0;
  std::unique_ptr<Gl> gl_;
};

}  // namespace bacsim::sim
