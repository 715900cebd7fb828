// Texture sampling, written out so every GPU filters alike: bilinear between the four
// nearest texel centres, repeat wrap, no mipmaps (a minified map aliases, identically in
// both renderers). Twin: viewer/reference/texture.py. Texels are linear float32; colour
// maps were sRGB-decoded when loaded (viewer/textures.py), so filtering mixes linear values.

// The bilinear filter at uv (v up, row 0 at v = 0): texel centres at (i + 0.5)/size,
// t = fract(uv) size - 0.5, weights f = t - floor(t); a texel index past an edge wraps.
vec4 sample_bilinear(sampler2D texels, vec2 uv) {
    ivec2 size = textureSize(texels, 0);
    vec2 t = fract(uv) * vec2(size) - 0.5;
    vec2 cell = floor(t);
    vec2 f = t - cell;
    ivec2 i0 = ivec2(cell);
    ivec2 i1 = i0 + 1;
    i0 = ivec2(i0.x < 0 ? size.x - 1 : i0.x, i0.y < 0 ? size.y - 1 : i0.y);
    i1 = ivec2(i1.x >= size.x ? 0 : i1.x, i1.y >= size.y ? 0 : i1.y);
    vec4 bottom = texelFetch(texels, ivec2(i0.x, i0.y), 0) * (1.0 - f.x) + texelFetch(texels, ivec2(i1.x, i0.y), 0) * f.x;
    vec4 top = texelFetch(texels, ivec2(i0.x, i1.y), 0) * (1.0 - f.x) + texelFetch(texels, ivec2(i1.x, i1.y), 0) * f.x;
    return bottom * (1.0 - f.y) + top * f.y;
}
