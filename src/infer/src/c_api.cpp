// C API: thin wrappers that turn every exception into a return code and a message.
#include "softdeca/infer/c_api.h"

#include <algorithm>
#include <cstring>
#include <new>
#include <string>

#include "softdeca/infer/rig.hpp"

using softdeca::infer::Context;
using softdeca::infer::Model;

struct sdi_model {
  std::shared_ptr<const Model> model;
};

struct sdi_context {
  Context context;
  std::string last_error;
  explicit sdi_context(std::shared_ptr<const Model> m) : context(std::move(m)) {}
};

namespace {

void copy_message(const std::string& msg, char* buf, size_t len) {
  if (!buf || len == 0) return;
  const size_t n = std::min(len - 1, msg.size());
  std::memcpy(buf, msg.data(), n);
  buf[n] = '\0';
}

// Runs f on ctx; an exception becomes SDI_ERROR with its message kept in ctx.
template <typename F>
int guarded(sdi_context* ctx, F&& f) {
  if (!ctx) return SDI_BAD_ARGUMENT;
  try {
    f(ctx->context);
    ctx->last_error.clear();
    return SDI_OK;
  } catch (const std::exception& e) {
    try { ctx->last_error = e.what(); } catch (...) {}
  } catch (...) {
    try { ctx->last_error = "unknown error"; } catch (...) {}
  }
  return SDI_ERROR;
}

}  // namespace

extern "C" {

int sdi_model_load(const char* path, sdi_model** model, char* errbuf, size_t errlen) {
  if (!model) return SDI_BAD_ARGUMENT;
  *model = nullptr;
  if (!path) {
    copy_message("sdi_model_load: path is NULL", errbuf, errlen);
    return SDI_BAD_ARGUMENT;
  }
  try {
    *model = new sdi_model{Model::load(path)};
    copy_message("", errbuf, errlen);
    return SDI_OK;
  } catch (const std::exception& e) {
    copy_message(e.what(), errbuf, errlen);
  } catch (...) {
    copy_message("unknown error", errbuf, errlen);
  }
  return SDI_ERROR;
}

void sdi_model_free(sdi_model* model) { delete model; }

uint32_t sdi_num_vertices(const sdi_model* m) { return m ? m->model->num_vertices() : 0; }
uint32_t sdi_num_faces(const sdi_model* m) { return m ? uint32_t(m->model->num_faces()) : 0; }
uint32_t sdi_num_shapes(const sdi_model* m) { return m ? uint32_t(m->model->num_shapes()) : 0; }
uint32_t sdi_num_materials(const sdi_model* m) { return m ? uint32_t(m->model->num_materials()) : 0; }

const uint32_t* sdi_faces(const sdi_model* m) { return m ? m->model->faces().data() : nullptr; }

const char* sdi_blendshape_name(const sdi_model* m, uint32_t i) {
  if (!m || i >= m->model->blendshape_names().size()) return nullptr;
  return m->model->blendshape_names()[i].c_str();
}

const char* sdi_material_name(const sdi_model* m, uint32_t i) {
  if (!m || i >= m->model->material_names().size()) return nullptr;
  return m->model->material_names()[i].c_str();
}

int sdi_shape_index(const sdi_model* m, const char* name) {
  if (!m || !name) return -1;
  return m->model->shape_index(name);
}

sdi_context* sdi_context_create(const sdi_model* m) {
  if (!m) return nullptr;
  try {
    return new sdi_context(m->model);
  } catch (...) {
    return nullptr;
  }
}

void sdi_context_free(sdi_context* ctx) { delete ctx; }

int sdi_set_identity(sdi_context* ctx, const float* neutral, const float* deltas) {
  return guarded(ctx, [&](Context& c) {
    const std::size_t n3 = 3ull * c.model().num_vertices();
    c.set_identity(neutral, n3, deltas, softdeca::infer::kNumShapes * n3);
  });
}

int sdi_set_identity_file(sdi_context* ctx, const char* path) {
  return guarded(ctx, [&](Context& c) {
    if (!path) throw softdeca::infer::Error("sdi_set_identity_file", "", "path", "NULL (expected a file)");
    c.set_identity_file(path);
  });
}

int sdi_set_rig_threshold(sdi_context* ctx, float mm) {
  return guarded(ctx, [&](Context& c) { c.set_rig_threshold(mm); });
}

double sdi_rig_prune_bound(const sdi_context* ctx) { return ctx ? ctx->context.rig_prune_bound_mm() : -1.0; }

int sdi_set_material(sdi_context* ctx, const double* params, size_t n) {
  return guarded(ctx, [&](Context& c) { c.set_material(params, n); });
}

int sdi_evaluate(sdi_context* ctx, const float* weights, size_t n, float* out_positions) {
  return guarded(ctx, [&](Context& c) { c.evaluate(weights, n, out_positions); });
}

const char* sdi_last_error(const sdi_context* ctx) { return ctx ? ctx->last_error.c_str() : "null context"; }

}  // extern "C"
