// OSMesa off-screen rendering, in the order MuJoCo needs it: context, MakeCurrent, mjr_makeContext,
// mjr_setBuffer(mjFB_OFFSCREEN), mjv_updateScene, mjr_render, read back, bottom-up row flip.
#include "bacsim/sim/render.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>
#include <stdexcept>

namespace bacsim::sim {

namespace {

// Luma (BT.601) with integer weights summing to 256: (77 R + 150 G + 29 B + 128) / 256, at most
// 65408, so 16-bit lanes hold it exactly and the compiler vectorises the row loops.
inline uint8_t Luma(uint16_t r, uint16_t g, uint16_t b) {
  return static_cast<uint8_t>(static_cast<uint16_t>(77 * r + 150 * g + 29 * b + 128) >> 8);
}

// How far a box, sphere or ellipsoid reaches from its centre along the unit direction f (its
// support function); -1 for other types.
float Reach(const mjvGeom& g, const float f[3]) {
  float along[3];  // f on the geom's axes, the columns of its row-major mat
  for (int k = 0; k < 3; ++k) along[k] = f[0] * g.mat[k] + f[1] * g.mat[3 + k] + f[2] * g.mat[6 + k];
  switch (g.type) {
    case mjGEOM_BOX:
      return g.size[0] * std::abs(along[0]) + g.size[1] * std::abs(along[1]) + g.size[2] * std::abs(along[2]);
    case mjGEOM_SPHERE:
      return g.size[0];
    case mjGEOM_ELLIPSOID: {
      float r2 = 0.0f;
      for (int k = 0; k < 3; ++k) r2 += g.size[k] * g.size[k] * along[k] * along[k];
      return std::sqrt(r2);
    }
    default:
      return -1.0f;
  }
}

// Whether the depth buffer can change a pixel of the scene seen from its camera: not when at most
// one geom reaches in front of the camera and it is a closed convex solid (box, sphere, ellipsoid)
// drawn with back faces culled, whose front faces cover each pixel once. A geom is behind when
// all of it lies behind the camera's plane (then clipped); any other geom type needs the buffer.
bool NeedsDepth(const mjvScene& scn) {
  if (!scn.flags[mjRND_CULL_FACE] || scn.flags[mjRND_WIREFRAME]) return true;
  const mjvGLCamera cam = mjv_averageCamera(scn.camera, scn.camera + 1);
  int in_front = 0;
  for (int i = 0; i < scn.ngeom; ++i) {
    const mjvGeom& g = scn.geoms[i];
    const float reach = Reach(g, cam.forward);
    if (reach < 0.0f) return true;
    float ahead = 0.0f;  // the centre's distance along the view direction
    for (int c = 0; c < 3; ++c) ahead += (g.pos[c] - cam.pos[c]) * cam.forward[c];
    if (ahead + reach >= 0.0f && ++in_front > 1) return true;
  }
  return false;
}

}  // namespace

struct Renderer::Gl {
  OSMesaContext context = nullptr;
  std::vector<uint8_t> window;  // OSMesa's window buffer (RGBA); MuJoCo draws into its own FBO
  std::vector<uint8_t> rgba;    // bottom-up RGBA read back from the off-screen buffer
  mjvScene scene;
  mjvCamera camera;
  mjvOption option;
  mjrContext context_mj;
};

Renderer::Renderer(const mjModel* m, const std::string& camera_name, int width_px, int height_px, bool lights)
    : m_(m), width_px_(width_px), height_px_(height_px), lights_(lights) {
  if (!m) throw std::invalid_argument("Renderer: model is null");
  camera_id_ = mj_name2id(m, mjOBJ_CAMERA, camera_name.c_str());
  if (camera_id_ < 0) {
    throw std::invalid_argument("Renderer: the model has no camera named '" + camera_name + "'");
  }
  if (width_px < 1 || height_px < 1 || width_px > m->vis.global.offwidth || height_px > m->vis.global.offheight) {
    throw std::invalid_argument(
        "Renderer: image " + std::to_string(width_px) + " x " + std::to_string(height_px) +
        " px does not fit the model's off-screen buffer " + std::to_string(m->vis.global.offwidth) + " x " +
        std::to_string(m->vis.global.offheight) + " (set <visual><global offwidth offheight/>)");
  }
  // 0: llvmpipe rasterises in the calling thread (no hand-off between threads): 6% faster than 1
  // with two renderers on two cores (bacsim run paper --tracks 12), 2 is slower still. Renderers
  // of one process share OSMesa's one llvmpipe screen, whose rasteriser takes one scene at a
  // time: they take turns; renderers in separate processes do not (docs/measurements.md).
  setenv("LP_NUM_THREADS", "0", /*overwrite=*/0);

  gl_ = std::make_unique<Gl>();
  OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 8, nullptr);
  if (!ctx) throw std::runtime_error("Renderer: OSMesaCreateContextExt failed");
  gl_->context = ctx;
  gl_->window.resize(static_cast<size_t>(width_px) * height_px * 4);
  gl_->rgba.resize(static_cast<size_t>(width_px) * height_px * 4);
  if (!OSMesaMakeCurrent(ctx, gl_->window.data(), GL_UNSIGNED_BYTE, width_px_, height_px_)) {
    OSMesaDestroyContext(ctx);
    throw std::runtime_error("Renderer: OSMesaMakeCurrent failed");
  }

  mjv_defaultScene(&gl_->scene);
  mjv_defaultCamera(&gl_->camera);
  mjv_defaultOption(&gl_->option);
  // Sites are MuJoCo's markers of frames (the IMU sites), not things a camera sees; 16 spheres
  // cost llvmpipe ~0.2 ms of vertex work a frame even behind the camera, where they are.
  for (int g = 0; g < mjNGROUP; ++g) gl_->option.sitegroup[g] = 0;
  mjr_defaultContext(&gl_->context_mj);
  mjv_makeScene(m, &gl_->scene, 1000);
  mjr_makeContext(m, &gl_->context_mj, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &gl_->context_mj);
  if (gl_->context_mj.currentBuffer != mjFB_OFFSCREEN) {
    mjr_freeContext(&gl_->context_mj);
    mjv_freeScene(&gl_->scene);
    OSMesaDestroyContext(ctx);
    throw std::runtime_error("Renderer: the off-screen framebuffer is not available");
  }
  // No shadow map (a 4096^2 depth pass per light costs llvmpipe ~10 ms a frame), no reflections,
  // no skybox: none of them is seen on an emissive screen.
  if (!lights_) {
    gl_->scene.flags[mjRND_SHADOW] = 0;
    gl_->scene.flags[mjRND_REFLECTION] = 0;
    gl_->scene.flags[mjRND_SKYBOX] = 0;
  }
  gl_->camera.type = mjCAMERA_FIXED;
  gl_->camera.fixedcamid = camera_id_;
}

Renderer::~Renderer() {
  MakeCurrent();
  mjr_freeContext(&gl_->context_mj);
  mjv_freeScene(&gl_->scene);
  OSMesaDestroyContext(gl_->context);
}

void Renderer::MakeCurrent() {
  if (OSMesaGetCurrentContext() == gl_->context) return;
  if (!OSMesaMakeCurrent(gl_->context, gl_->window.data(), GL_UNSIGNED_BYTE, width_px_, height_px_)) {
    throw std::runtime_error("Renderer: OSMesaMakeCurrent failed");
  }
  mjr_setBuffer(mjFB_OFFSCREEN, &gl_->context_mj);
}

void Renderer::Draw(const mjData* d) {
  MakeCurrent();
  // mjv_updateScene only reads the state; its signature is not const.
  mjv_updateScene(m_, const_cast<mjData*>(d), &gl_->option, nullptr, &gl_->camera, mjCAT_ALL, &gl_->scene);
  if (!lights_) {
    // The screen is self-luminous (emission 1). Light would add to the emission and clip at white,
    // which darkens nothing but brightens the grey of every black/white edge: the tags' black
    // borders then look ~0.3 px smaller (measured), a bias of the reference. Lights off.
    for (int i = 0; i < gl_->scene.nlight; ++i) {
      mjvLight& l = gl_->scene.lights[i];
      for (int c = 0; c < 3; ++c) l.ambient[c] = l.diffuse[c] = l.specular[c] = 0.0f;
      l.castshadow = 0;
    }
  }
  const mjrRect viewport = {0, 0, width_px_, height_px_};
  // MuJoCo clears colour and depth but not stencil, which llvmpipe then does as a masked
  // read-modify-write of every depth-stencil word; clearing the (unused) stencil first merges
  // the two into one plain fill. The depth and colour values are MuJoCo's.
  UseDepth(!skip_unneeded_depth_ || lights_ || NeedsDepth(gl_->scene));
  if (depth_attached_) {
    glClear(GL_STENCIL_BUFFER_BIT);
  } else {
    ++frames_without_depth_;
  }
  mjr_render(viewport, &gl_->scene, &gl_->context_mj);
}

void Renderer::UseDepth(bool on) {
  if (on == depth_attached_) return;
  // Without a depth attachment GL passes every depth test and clears no depth: llvmpipe then
  // neither clears nor tests a depth-stencil word per pixel.
  const mjrContext& con = gl_->context_mj;
  glBindFramebuffer(GL_FRAMEBUFFER, con.offFBO);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, on ? con.offDepthStencil : 0);
  depth_attached_ = on;
}

void Renderer::Read(uint8_t* grey, const PixelRect* region) {
  const int w = width_px_, h = height_px_;
  const PixelRect r = region ? region->GrownClipped(0, w, h) : PixelRect{0, 0, w, h};
  if (r.Empty()) {
    std::fill(grey, grey + static_cast<size_t>(w) * h, uint8_t{0});
    return;
  }
  const mjrContext& con = gl_->context_mj;
  if (con.offSamples > 0) {
    // The multisampled buffer is resolved by MuJoCo's read (a blit) of the whole image, in RGB.
    const mjrRect viewport = {0, 0, w, h};
    std::vector<uint8_t>& rgb = gl_->rgba;  // 3 of its 4 bytes a pixel
    mjr_readPixels(rgb.data(), nullptr, viewport, &gl_->context_mj);
    for (int y = 0; y < h; ++y) {
      const uint8_t* src = rgb.data() + static_cast<size_t>(h - 1 - y) * w * 3;
      uint8_t* dst = grey + static_cast<size_t>(y) * w;
      const bool row_in = y >= r.y0 && y < r.y1;
      for (int x = 0; x < w; ++x) {
        dst[x] = row_in && x >= r.x0 && x < r.x1 ? Luma(src[3 * x], src[3 * x + 1], src[3 * x + 2]) : 0;
      }
    }
    return;
  }
  // The off-screen buffer read in its own format, RGBA8: Mesa copies it, where MuJoCo's RGB read
  // converts pixel by pixel (0.3 ms a frame). The same pixel values either way. GL's rows are
  // bottom-up: image rows [y0, y1) are GL rows [h - y1, h - y0).
  const int rw = r.x1 - r.x0, rh = r.y1 - r.y0;
  glBindFramebuffer(GL_READ_FRAMEBUFFER, con.offFBO);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadPixels(r.x0, h - r.y1, rw, rh, GL_RGBA, GL_UNSIGNED_BYTE, gl_->rgba.data());
  std::fill(grey, grey + static_cast<size_t>(r.y0) * w, uint8_t{0});
  for (int y = r.y0; y < r.y1; ++y) {
    const uint8_t* src = gl_->rgba.data() + static_cast<size_t>(r.y1 - 1 - y) * rw * 4;
    uint8_t* row = grey + static_cast<size_t>(y) * w;
    std::fill(row, row + r.x0, uint8_t{0});
    uint8_t* dst = row + r.x0;
    for (int x = 0; x < rw; ++x) dst[x] = Luma(src[4 * x], src[4 * x + 1], src[4 * x + 2]);
    std::fill(row + r.x1, row + w, uint8_t{0});
  }
  std::fill(grey + static_cast<size_t>(r.y1) * w, grey + static_cast<size_t>(h) * w, uint8_t{0});
}

void Renderer::RenderGrey(const mjData* d, uint8_t* grey, const PixelRect* region) {
  Draw(d);
  Read(grey, region);
}

void Renderer::SetMipmapping(bool on) {
  if (on == mipmapping_) return;
  MakeCurrent();
  const mjrContext& con = gl_->context_mj;
  for (int t = 0; t < con.ntexture; ++t) {
    if (con.textureType[t] != mjTEXTURE_2D) continue;
    glBindTexture(GL_TEXTURE_2D, con.texture[t]);
    // MuJoCo's own setting (mjr_uploadTexture) is GL_LINEAR_MIPMAP_LINEAR.
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, on ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR);
  }
  glBindTexture(GL_TEXTURE_2D, 0);
  mipmapping_ = on;
}

void Renderer::UploadTexture(int tex_id) {
  if (tex_id < 0 || tex_id >= m_->ntex) {
    throw std::out_of_range("Renderer::UploadTexture: texture id " + std::to_string(tex_id) + " not in [0, " +
                            std::to_string(m_->ntex) + ")");
  }
  MakeCurrent();
  mjr_uploadTexture(m_, &gl_->context_mj, tex_id);
  if (!mipmapping_) {
    // The upload sets MuJoCo's minification filter again.
    mipmapping_ = true;
    SetMipmapping(false);
  }
}

}  // namespace bacsim::sim
