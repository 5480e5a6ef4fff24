/* C API of the softdeca inference library, for game engines and other languages.
 * Every function returns 0 on success and a nonzero code on failure (no exception crosses this
 * boundary); sdi_last_error(ctx) / the errbuf of sdi_model_load say why.
 * A model is immutable and may be shared by many threads; a context belongs to one thread. */
#ifndef SOFTDECA_INFER_C_API_H
#define SOFTDECA_INFER_C_API_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sdi_model sdi_model;
typedef struct sdi_context sdi_context;

enum { SDI_OK = 0, SDI_ERROR = 1, SDI_BAD_ARGUMENT = 2 };

/* Loads a .sdm file into *model; on failure *model is NULL and errbuf (errlen bytes, may be
 * NULL) holds the message, NUL-terminated. */
int sdi_model_load(const char* path, sdi_model** model, char* errbuf, size_t errlen);
void sdi_model_free(sdi_model* model);

uint32_t sdi_num_vertices(const sdi_model* model);
uint32_t sdi_num_faces(const sdi_model* model);
uint32_t sdi_num_shapes(const sdi_model* model);    /* 52 */
uint32_t sdi_num_materials(const sdi_model* model); /* D_mat */
/* F*3 vertex indices (row-major), owned by the model. */
const uint32_t* sdi_faces(const sdi_model* model);
/* Name of blendshape i (Apple's order), owned by the model; NULL when i is out of range. */
const char* sdi_blendshape_name(const sdi_model* model, uint32_t i);
/* Name of material parameter i; NULL when out of range. */
const char* sdi_material_name(const sdi_model* model, uint32_t i);
/* Index of a blendshape by any common spelling (eyeBlinkLeft, EyeBlinkLeft, eyeBlink_L); -1 when
 * unknown. */
int sdi_shape_index(const sdi_model* model, const char* name);

/* A context at the model's default identity and material; NULL on failure (out of memory). */
sdi_context* sdi_context_create(const sdi_model* model);
void sdi_context_free(sdi_context* ctx);

/* neutral: V*3 floats; deltas: 52*V*3 floats (shape-major). */
int sdi_set_identity(sdi_context* ctx, const float* neutral, const float* deltas);
int sdi_set_identity_file(sdi_context* ctx, const char* path);
/* Delta rows with max |x|,|y|,|z| <= mm are dropped from the rig at the next set_identity
 * (default 1e-5 mm; 0 keeps every non-zero row); mm finite and >= 0. */
int sdi_set_rig_threshold(sdi_context* ctx, float mm);
/* The current identity's pruning error bound (mm): the most dropped rows move a vertex for
 * weights in 0..1; -1 for a null ctx. */
double sdi_rig_prune_bound(const sdi_context* ctx);
/* n must be the model's number of material parameters. */
int sdi_set_material(sdi_context* ctx, const double* params, size_t n);
/* weights: n (= 52) floats in 0..1; out_positions: V*3 floats. */
int sdi_evaluate(sdi_context* ctx, const float* weights, size_t n, float* out_positions);
/* Message of the last failed call on ctx ("" when none); owned by ctx. */
const char* sdi_last_error(const sdi_context* ctx);

#ifdef __cplusplus
}
#endif

#endif /* SOFTDECA_INFER_C_API_H */
