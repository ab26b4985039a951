// composite.frag.glsl - the volume's float image over a host's framebuffer (VTK's).
//
// Per pixel the image gives a radiance C and a transmittance T per RGB channel, so that
// the host's colour becomes C + dst T: pass 0 multiplies (blend GL_ZERO, GL_SRC_COLOR) by
// (T, t), pass 1 adds (GL_ONE, GL_ONE) (C, 1 - t), t the mean transmittance, which makes
// the host's alpha 1 - t + a t (premultiplied "over"). Two passes rather than one
// dual-source pass, so that any number of host draw buffers works.
// u_source: 0 absorption (T = exp(-tau) of the image, C = 1 - T: absorbing matter drawn
// white), 1 emission (C the image, T = exp(-tau) of u_tau), 2 transfer function (C the
// image's rgb, T its a); 3: the image itself, added to an absorption frame's own target
// (phx_gl_add_image: optical depths summed on the CPU), one pass with blend GL_ONE, GL_ONE.

uniform sampler2D u_image;
uniform sampler2D u_tau;
uniform ivec2 u_origin; // the image's lower-left pixel in the host's window
uniform int u_source;
uniform int u_pass;
uniform int u_gray; // one band: shown in every channel

out vec4 o_color;

void main() {
  ivec2 p = ivec2(gl_FragCoord.xy) - u_origin;
  vec4 v = texelFetch(u_image, p, 0);
  if (u_source == 3) {
    o_color = v;
    return;
  }
  vec4 tau = texelFetch(u_tau, p, 0);
  if (u_gray != 0) {
    v = v.rrrr;
    tau = tau.rrrr;
  }
  vec3 T, C;
  if (u_source == 0) {
    T = exp(-v.rgb);
    C = 1.0 - T;
  } else if (u_source == 1) {
    T = exp(-tau.rgb);
    C = v.rgb;
  } else {
    T = vec3(v.a);
    C = v.rgb;
  }
  float t = (T.r + T.g + T.b) / 3.0;
  o_color = u_pass == 0 ? vec4(T, t) : vec4(C, 1.0 - t);
}
