  // ------------------------------------------------------------------ targets

  const GL_FORMATS = {
    rgba8: [gl.RGBA8, gl.RGBA, gl.UNSIGNED_BYTE],
    r8: [gl.R8, gl.RED, gl.UNSIGNED_BYTE],
    rgba16f: [gl.RGBA16F, gl.RGBA, gl.FLOAT],
    rg16f: [gl.RG16F, gl.RG, gl.FLOAT],
    r16f: [gl.R16F, gl.RED, gl.FLOAT],
    rgba32f: [gl.RGBA32F, gl.RGBA, gl.FLOAT],
    rg32f: [gl.RG32F, gl.RG, gl.FLOAT],
    r32f: [gl.R32F, gl.RED, gl.FLOAT],
  };

  function roundHalfEven(x) {
    const r = Math.round(x);
    return Math.abs(x % 1) === 0.5 && r % 2 !== 0 ? r - 1 : r;
  }

  function resolvedSize(t, screen) {
    if (t.kind === "keyboard") return [256, 3];
    if (t.faces) return [t.faces[0].width, t.faces[0].width];
    if (t.image) return [t.image.width, t.image.height];
    if (t.size) return t.kind === "cube" ? [t.size[0], t.size[0]] : t.size.slice();
    const scale = t.scale === null ? 1 : t.scale;
    return [Math.max(1, roundHalfEven(screen[0] * scale)), Math.max(1, roundHalfEven(screen[1] * scale))];
  }

  async function decodeImage(image) {
    // texels in the array's row order (row 0 first), as the lab uploads them
    if (image.float32) return new Float32Array(decodeBase64(image.float32).buffer);
    const blob = new Blob([decodeBase64(image.png)], { type: "image/png" });
    const bitmap = await createImageBitmap(blob, { premultiplyAlpha: "none", colorSpaceConversion: "none" });
    return bitmap;
  }

  class Target {
    constructor(name, t, size, decoded) {
      this.name = name;
      this.t = t;
      this.size = size;
      this.format = GL_FORMATS[t.format];
      this.isFloat = t.format.endsWith("f");
      if (this.isFloat && !floatTargets && t.kind !== "keyboard") {
        throw new Error(`target '${name}': ${t.format} needs EXT_color_buffer_float, which this browser lacks`);
      }
      this.bindPoint = t.kind === "3d" ? gl.TEXTURE_3D : t.kind === "cube" ? gl.TEXTURE_CUBE_MAP : gl.TEXTURE_2D;
      this.textures = [];
      this.framebuffers = [];
      this.front = 0;
      this.decoded = decoded;
      for (let i = 0; i < (t.ping_pong ? 2 : 1); i++) this.textures.push(this.makeTexture());
      if (t.kind === "2d") {
        for (const tex of this.textures) this.framebuffers.push(framebufferFor(tex, !decoded));
      } else if (t.kind === "cube") {
        // a cube pass draws its six faces stacked in one image, then copies them in
        this.faceTexture = gl.createTexture();
        gl.bindTexture(gl.TEXTURE_2D, this.faceTexture);
        gl.texStorage2D(gl.TEXTURE_2D, 1, this.format[0], size[0], 6 * size[0]);
        this.faceFramebuffer = framebufferFor(this.faceTexture, true);
      } else if (t.kind === "3d") {
        this.layerFramebuffer = gl.createFramebuffer();
      }
    }

    makeTexture() {
      const t = this.t, size = this.size, [internal, format, type] = this.format;
      const tex = gl.createTexture();
      const point = this.bindPoint;
      gl.bindTexture(point, tex);
      gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
      gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
      gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
      gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
      const mip = t.filter === "mipmap";
      const levels = mip ? Math.floor(Math.log2(Math.max(...size))) + 1 : 1;
      if (t.kind === "3d") {
        gl.texStorage3D(point, levels, internal, size[0], size[1], size[2]);
        if (t.volume) {
          const texels = t.volume.uint8 ? decodeBase64(t.volume.uint8) : new Float32Array(decodeBase64(t.volume.float32).buffer);
          gl.texSubImage3D(point, 0, 0, 0, 0, size[0], size[1], size[2], format, type, texels);
        }
      } else if (t.kind === "cube") {
        gl.texStorage2D(point, levels, internal, size[0], size[1]);
        for (let face = 0; face < 6; face++) {
          const target = gl.TEXTURE_CUBE_MAP_POSITIVE_X + face;
          if (this.decoded) gl.texSubImage2D(target, 0, 0, 0, size[0], size[1], format, type, this.decoded[face]);
          else gl.texSubImage2D(target, 0, 0, 0, size[0], size[1], format, type, zeros(t.format, size[0] * size[1]));
        }
      } else {
        gl.texStorage2D(point, levels, internal, size[0], size[1]);
        if (this.decoded) gl.texSubImage2D(point, 0, 0, 0, size[0], size[1], format, type, this.decoded);
      }
      let filter = t.filter === "nearest" ? gl.NEAREST : gl.LINEAR;
      if (this.t.format.endsWith("32f") && !floatLinear) filter = gl.NEAREST;
      gl.texParameteri(point, gl.TEXTURE_MAG_FILTER, filter);
      gl.texParameteri(point, gl.TEXTURE_MIN_FILTER, mip ? gl.LINEAR_MIPMAP_LINEAR : filter);
      if (t.kind !== "cube") {
        const wrap = t.wrap === "repeat" ? gl.REPEAT : t.wrap === "mirror" ? gl.MIRRORED_REPEAT : gl.CLAMP_TO_EDGE;
        gl.texParameteri(point, gl.TEXTURE_WRAP_S, wrap);
        gl.texParameteri(point, gl.TEXTURE_WRAP_T, wrap);
        if (t.kind === "3d") gl.texParameteri(point, gl.TEXTURE_WRAP_R, wrap);
      } else {
        for (const p of [gl.TEXTURE_WRAP_S, gl.TEXTURE_WRAP_T, gl.TEXTURE_WRAP_R]) gl.texParameteri(point, p, gl.CLAMP_TO_EDGE);
      }
      if (mip) gl.generateMipmap(point);
      return tex;
    }

    get frontTexture() { return this.textures[this.front]; }
    get backIndex() { return this.t.ping_pong ? 1 - this.front : 0; }
    swap() { if (this.t.ping_pong) this.front = 1 - this.front; }

    withDepth() {
      if (!this.depth) {
        this.depth = gl.createRenderbuffer();
        gl.bindRenderbuffer(gl.RENDERBUFFER, this.depth);
        gl.renderbufferStorage(gl.RENDERBUFFER, gl.DEPTH_COMPONENT24, this.size[0], this.size[1]);
        for (const fb of this.framebuffers) {
          gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
          gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, this.depth);
        }
      }
      return this.framebuffers;
    }

    afterWrite() {
      const back = this.textures[this.backIndex];
      if (this.t.kind === "cube") {
        const s = this.size[0];
        gl.bindFramebuffer(gl.READ_FRAMEBUFFER, this.faceFramebuffer);
        gl.bindTexture(gl.TEXTURE_CUBE_MAP, back);
        for (let face = 0; face < 6; face++) {
          gl.copyTexSubImage2D(gl.TEXTURE_CUBE_MAP_POSITIVE_X + face, 0, 0, 0, 0, face * s, s, s);
        }
        gl.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
      }
      if (this.t.filter === "mipmap") {
        gl.bindTexture(this.bindPoint, back);
        gl.generateMipmap(this.bindPoint);
      }
    }

    release() {
      for (const fb of this.framebuffers) gl.deleteFramebuffer(fb);
      for (const tex of this.textures) gl.deleteTexture(tex);
      if (this.faceTexture) { gl.deleteFramebuffer(this.faceFramebuffer); gl.deleteTexture(this.faceTexture); }
      if (this.layerFramebuffer) gl.deleteFramebuffer(this.layerFramebuffer);
      if (this.depth) gl.deleteRenderbuffer(this.depth);
    }
  }

  function zeros(format, texels) {
    const comps = data.formats[format][0];
    return format.endsWith("f") ? new Float32Array(texels * comps) : new Uint8Array(texels * comps);
  }

  function framebufferFor(tex, clear) {
    const fb = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, tex, 0);
    if (clear) {
      gl.clearColor(0, 0, 0, 0); // a buffer starts at zero, as Shadertoy's do
      gl.clear(gl.COLOR_BUFFER_BIT);
    }
    return fb;
  }

