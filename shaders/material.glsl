// The material at a surface point: the Object block's factors times the maps and the vertex
// colour the scene uses (KD_MAP, KS_MAP, SHININESS_MAP, VERTEX_COLOR). Twin: surface_material
// in viewer/reference/texture.py. Included after frame.glsl by mesh.vert and mesh.frag.
//   k_d = kd * kd_map(uv) * vertex colour,  k_s = ks * ks_map(uv),  shininess = s * shininess_map(uv)

#include "texture.glsl"

#define TEXTURE_MAPS (KD_MAP || KS_MAP || SHININESS_MAP)
#define MATERIAL_INPUTS (TEXTURE_MAPS || VERTEX_COLOR)

#if KD_MAP
uniform sampler2D kd_map;
#endif
#if KS_MAP
uniform sampler2D ks_map;
#endif
#if SHININESS_MAP
uniform sampler2D shininess_map;
#endif

#if MATERIAL_INPUTS
Material surface_material(vec2 uv, vec3 vertex_kd) {
    Material material = object_material();
#if KD_MAP
    material.kd *= sample_bilinear(kd_map, uv).rgb;
#endif
#if VERTEX_COLOR
    material.kd *= vertex_kd;
#endif
#if KS_MAP
    material.ks *= sample_bilinear(ks_map, uv).rgb;
#endif
#if SHININESS_MAP
    material.shininess *= sample_bilinear(shininess_map, uv).r;
#endif
    return material;
}
#endif
