/* poe view: the page's viewer (three.js r111, vendored and inlined; no network access).
 *
 * Shows the plan in the global POE_DATA (format "poe-view/1", from `poe view`): the arm (a
 * THREE.Group per link frame, posed per animation frame), the fixed base parts, the obstacles
 * (translucent red), the desired tool path (blue), the actual one up to the time shown (orange)
 * with a marker at the tool and, with a clearance in the file, the arm coloured by it (green at
 * >= 2 x margin, yellow, red at <= margin) and the closest pair (purple); beside it the joint table
 * and the θ, θ̇, τ (and clearance) plots, limits dashed. World z up; m, rad, s. Between animation
 * frames the poses are interpolated (positions linearly, orientations by slerp), as are the numbers.
 *
 * URL hash: #t=0, #t=end, #t=1.25 show that time (s, clamped), paused; #t=1.25&play then play;
 * no hash: start at the first frame and play once (at real time x speed).
 * Keys: space play/pause, left/right one animation frame, Home/End the first/last frame.
 *
 * For tests (a headless browser's --dump-dom), on <body>: data-poe-status ("loading", then "ready"
 * once the first frame at the requested time is rendered, or "error: <the first error>", also a
 * later one); data-poe-time (the time shown, 3 decimals); data-poe-viewport ("width,height" of the
 * window); data-poe-canvas and data-poe-hud ("x,y,width,height" in CSS px of the 3D canvas and of
 * its text overlay, which changes with the time); data-poe-webgl ("yes"/"no"). Errors
 * (window.onerror, unhandled rejections, console.error) are listed in #poe-errors, console.warn in
 * #poe-warnings (the page's inline script installs the hooks).
 */
(function () {
  "use strict";

  var body = document.body;
  var $ = function (id) { return document.getElementById(id); };
  var V3 = function (x, y, z) { return new THREE.Vector3(x || 0, y || 0, z || 0); };
  function fail(what) { if (window.poeRecordError) { window.poeRecordError(what); } else { body.dataset.poeStatus = "error: " + what; } }
  function showMessage(text) { var m = $("poe-message"); m.textContent = text; m.hidden = false; }
  function el(tag, cls, text) { // a new element with a class and text
    var e = document.createElement(tag);
    if (cls) { e.className = cls; }
    if (text != null) { e.textContent = text; }
    return e;
  }
  function txt(s) { return document.createTextNode(s); }

  var JOINT_COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
    "#7f7f7f", "#bcbd22", "#17becf", "#393b79", "#ad494a"];
  var C = { background: 0xf7f8fa, gridCenter: 0x8a94a3, grid: 0xd0d5dc, desired: 0x2f6fdb, actual: 0xf08c00,
    tool: 0xc2410c, closest: 0x9c36b5, obstacle: 0xe03131 };
  var FONT = "system-ui, 'DejaVu Sans', Arial, sans-serif";
  function hex(c) { return "#" + ("000000" + c.toString(16)).slice(-6); }
  function jointColor(j) { return JOINT_COLORS[j % JOINT_COLORS.length]; }
  function finite(x) { return typeof x === "number" && isFinite(x); }
  function lerp(a, b, s) { return a + (b - a) * s; }

  // ---------------------------------------------------------------- the data --------------------
  function validate(D) {
    if (!D || typeof D !== "object") { throw new Error("POE_DATA is missing"); }
    if (typeof D.format !== "string" || D.format.indexOf("poe-view/") !== 0) {
      throw new Error("POE_DATA.format is " + JSON.stringify(D.format) + ", expected \"poe-view/1\"");
    }
    var F = D.t && D.t.length, n = (D.joint_names || []).length, L = (D.frames || []).length;
    if (!F) { throw new Error("POE_DATA.t is empty"); }
    function rows(name, inner, nullable) { // F rows, each (unless null where allowed) of `inner` entries
      var a = D[name];
      if (!Array.isArray(a) || a.length !== F) {
        throw new Error("POE_DATA." + name + " has " + (Array.isArray(a) ? a.length : "no") + " rows, expected " + F);
      }
      for (var k = 0; inner !== undefined && k < F; k++) {
        if (!(nullable && a[k] == null) && (!Array.isArray(a[k]) || a[k].length !== inner)) {
          throw new Error("POE_DATA." + name + "[" + k + "] has " + (a[k] && a[k].length) + " entries, expected " + inner);
        }
      }
    }
    rows("q", n); rows("qd", n); rows("tau", n); rows("poses", L); rows("tool_path", 3, true);
    if (D.clearance != null) { rows("clearance"); }
    if (D.closest != null) { rows("closest", 2, true); }
    (D.shapes || []).forEach(function (s, k) {
      if (!(s.frame >= 0 && s.frame < L)) { throw new Error("POE_DATA.shapes[" + k + "].frame " + s.frame + " is not a frame index"); }
    });
    return { F: F, n: n };
  }

  // The animation interval holding `time`: frame i and the fraction a of the way to frame i+1.
  function locate(T, time) {
    var F = T.length;
    if (F < 2 || time <= T[0]) { return { i: 0, a: 0 }; }
    if (time >= T[F - 1]) { return { i: F - 2, a: 1 }; }
    var lo = 0, hi = F - 1;
    while (hi - lo > 1) { var mid = (lo + hi) >> 1; if (T[mid] <= time) { lo = mid; } else { hi = mid; } }
    return { i: lo, a: T[hi] > T[lo] ? (time - T[lo]) / (T[hi] - T[lo]) : 0 };
  }
  function lerpNum(x, y, a) { // null where both ends are null (or not numbers), else the other end
    if (!finite(x)) { return finite(y) ? y : null; }
    return finite(y) ? lerp(x, y, a) : x;
  }
  function at(series, loc) { return lerpNum(series[loc.i], series[Math.min(loc.i + 1, series.length - 1)], loc.a); }
  function atRow(rows, j, loc) { return lerpNum(rows[loc.i][j], rows[Math.min(loc.i + 1, rows.length - 1)][j], loc.a); }
  // The entries of rows[] at both ends of the interval (one standing in for a null other), or null.
  function ends(rows, loc) {
    var p = rows[loc.i], q = rows[Math.min(loc.i + 1, rows.length - 1)];
    if (p == null && q == null) { return null; }
    return p == null ? [q, q, 0] : q == null ? [p, p, 0] : [p, q, loc.a];
  }
  function lerp3(e, k) { // the interpolated 3-vector of ends e (k: the sub-array, or -1 for the entry)
    var p = k < 0 ? e[0] : e[0][k], q = k < 0 ? e[1] : e[1][k];
    return V3(lerp(p[0], q[0], e[2]), lerp(p[1], q[1], e[2]), lerp(p[2], q[2], e[2]));
  }
  function limitAt(D, key, j) { var a = D.limits && D.limits[key]; return a && finite(a[j]) ? a[j] : null; }

  // ---------------------------------------------------------------- the 3D view -----------------
  function webglAvailable() { // a throw-away context, released at once
    try {
      var gl = window.WebGLRenderingContext && (el("canvas").getContext("webgl") || el("canvas").getContext("experimental-webgl"));
      var lose = gl && gl.getExtension("WEBGL_lose_context");
      if (lose) { lose.loseContext(); }
      return !!gl;
    } catch (e) { return false; }
  }

  var UNIT = null; // unit shapes, scaled per mesh; three's cylinders run along y, ours along z
  function unitGeometry(type) {
    UNIT = UNIT || { cube: new THREE.BoxBufferGeometry(1, 1, 1), sphere: new THREE.SphereBufferGeometry(0.5, 40, 24),
      cylinder: new THREE.CylinderBufferGeometry(0.5, 0.5, 1, 40, 1).rotateX(Math.PI / 2) };
    return UNIT[type];
  }

  // A mesh for one shape record, posed in its parent (a frame's group, or the world).
  function shapeMesh(s, material) {
    var mesh, p = s.pose || [0, 0, 0, 0, 0, 0, 1];
    if (s.type === "triangles") {
      var pts = s.points || [], g = new THREE.BufferGeometry();
      g.setAttribute("position", new THREE.BufferAttribute(new Float32Array(pts.slice(0, pts.length - pts.length % 9)), 3));
      g.computeVertexNormals();
      material.side = THREE.DoubleSide;
      mesh = new THREE.Mesh(g, material);
    } else {
      if (!unitGeometry(s.type)) { throw new Error("unknown shape type " + JSON.stringify(s.type) + " (" + (s.name || "?") + ")"); }
      mesh = new THREE.Mesh(unitGeometry(s.type), material);
      var z = s.size || [0, 0, 0];
      mesh.scale.set(Math.max(z[0], 1e-6), Math.max(z[1], 1e-6), Math.max(z[2], 1e-6));
    }
    mesh.position.set(p[0], p[1], p[2]); mesh.quaternion.set(p[3], p[4], p[5], p[6]).normalize(); mesh.name = s.name || "";
    return mesh;
  }

  function solidMaterial(rec, fallback) { // the record's colour, [r, g, b, a] in 0..1 (or 0..255)
    var c = rec.color, m = new THREE.MeshStandardMaterial({ color: fallback, metalness: 0.15, roughness: 0.55 });
    if (Array.isArray(c) && c.length >= 3) {
      var k = (c[0] > 1 || c[1] > 1 || c[2] > 1) ? 1 / 255 : 1, a = finite(c[3]) ? (c[3] > 1 ? c[3] / 255 : c[3]) : 1;
      m.color.setRGB(c[0] * k, c[1] * k, c[2] * k);
      if (a < 0.999) { m.transparent = true; m.opacity = a; }
    }
    return m;
  }

  // A tube along a polyline of R-sided rings (parallel-transported), built so that segment k (points
  // k..k+1) owns indices [6Rk, 6R(k+1)): a draw range then shows the path up to any point.
  function tubeGeometry(points, radius, R) {
    var n = points.length, pos = new Float32Array(n * R * 3), nor = new Float32Array(n * R * 3), k, j;
    var P = points.map(function (p) { return V3(p[0], p[1], p[2]); }), tan = [];
    for (k = 0; k < n; k++) {
      var t = V3().subVectors(P[Math.min(k + 1, n - 1)], P[Math.max(k - 1, 0)]);
      tan.push(t.lengthSq() > 1e-18 ? t.normalize() : null);
    }
    for (k = 1; k < n; k++) { tan[k] = tan[k] || tan[k - 1]; } // a standstill keeps the last direction
    for (k = n - 2; k >= 0; k--) { tan[k] = tan[k] || tan[k + 1]; }
    for (k = 0; k < n; k++) { tan[k] = tan[k] || V3(1, 0, 0); }
    var t0 = tan[0], seed = Math.abs(t0.z) < 0.9 ? V3(0, 0, 1) : V3(1, 0, 0);
    var normal = V3().crossVectors(t0, seed).normalize(), binormal = V3(), dir = V3();
    for (k = 0; k < n; k++) {
      normal.addScaledVector(tan[k], -tan[k].dot(normal));
      if (normal.lengthSq() < 1e-12) { normal.crossVectors(tan[k], Math.abs(tan[k].z) < 0.9 ? V3(0, 0, 1) : V3(1, 0, 0)); }
      normal.normalize();
      binormal.crossVectors(tan[k], normal);
      for (j = 0; j < R; j++) {
        var ang = 2 * Math.PI * j / R, o = (k * R + j) * 3;
        dir.copy(normal).multiplyScalar(Math.cos(ang)).addScaledVector(binormal, Math.sin(ang));
        pos[o] = P[k].x + radius * dir.x; pos[o + 1] = P[k].y + radius * dir.y; pos[o + 2] = P[k].z + radius * dir.z;
        nor[o] = dir.x; nor[o + 1] = dir.y; nor[o + 2] = dir.z;
      }
    }
    var idx = new (n * R > 65535 ? Uint32Array : Uint16Array)(Math.max(n - 1, 0) * R * 6), w = 0;
    for (k = 0; k + 1 < n; k++) {
      for (j = 0; j < R; j++) {
        var i0 = k * R + j, i1 = k * R + (j + 1) % R, i2 = i0 + R, i3 = i1 + R;
        idx[w++] = i0; idx[w++] = i1; idx[w++] = i2; idx[w++] = i1; idx[w++] = i3; idx[w++] = i2;
      }
    }
    var g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.BufferAttribute(pos, 3)); g.setAttribute("normal", new THREE.BufferAttribute(nor, 3));
    g.setIndex(new THREE.BufferAttribute(idx, 1));
    return g;
  }

  // The non-null points, thinned to at most `most` (the last kept), and for each index of the
  // input the number of polyline segments that end at or before it.
  function thin(points, most) {
    var idx = [], keep = [], k;
    for (k = 0; k < points.length; k++) { if (Array.isArray(points[k])) { idx.push(k); } }
    var s = Math.max(1, Math.ceil(idx.length / most));
    for (k = 0; k < idx.length; k += s) { keep.push(idx[k]); }
    if (idx.length && keep[keep.length - 1] !== idx[idx.length - 1]) { keep.push(idx[idx.length - 1]); }
    var segUpTo = [], seg = 0, next = 1;
    for (k = 0; k < points.length; k++) {
      while (next < keep.length && keep[next] <= k) { seg++; next++; }
      segUpTo.push(seg);
    }
    return { pts: keep.map(function (i) { return points[i]; }), segUpTo: segUpTo };
  }

  function textSprite(text, color, worldHeight) { // a label that always faces the camera
    var c = el("canvas"), ctx = c.getContext("2d"), font = "bold 64px " + FONT;
    ctx.font = font; c.width = Math.ceil(ctx.measureText(text).width) + 16; c.height = 80;
    ctx.font = font; ctx.fillStyle = color; ctx.textBaseline = "middle"; ctx.textAlign = "center";
    ctx.fillText(text, c.width / 2, 42);
    var tex = new THREE.CanvasTexture(c), sp = new THREE.Sprite(new THREE.SpriteMaterial({ map: tex, depthTest: false, transparent: true }));
    tex.minFilter = THREE.LinearFilter; sp.scale.set(worldHeight * c.width / c.height, worldHeight, 1); sp.renderOrder = 10;
    return sp;
  }

  function niceStep(span, count) {
    var raw = span / Math.max(count, 1), p = Math.pow(10, Math.floor(Math.log10(raw))), m = raw / p;
    return (m < 1.5 ? 1 : m < 3 ? 2 : m < 7 ? 5 : 10) * p;
  }

  // The initial view direction (from the scene to the camera): from 32° above, 35° round from
  // square-on to the main horizontal direction of the desired tool path, on the side of the path
  // away from the robot's base (its front, for a path in front of it).
  function viewDirection(D, extent) {
    var pts = ((D.desired_path || []).length ? D.desired_path : D.tool_path).filter(Array.isArray), n = pts.length;
    var mx = 0, my = 0, sxx = 0, syy = 0, sxy = 0;
    pts.forEach(function (p) { mx += p[0] / n; my += p[1] / n; });
    pts.forEach(function (p) { var x = p[0] - mx, y = p[1] - my; sxx += x * x / n; syy += y * y / n; sxy += x * y / n; });
    var phi = 0.5 * Math.atan2(2 * sxy, sxx - syy), nx = -Math.sin(phi), ny = Math.cos(phi);
    var spread = 0.5 * (sxx + syy) + Math.sqrt(0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy);
    if (!n || Math.sqrt(spread) < 0.05 * extent) { // no main direction: look from where the path is
      var len = Math.hypot(mx, my);
      nx = len > 1e-6 ? mx / len : 1; ny = len > 1e-6 ? my / len : 0;
    } else if (nx * mx + ny * my < 0) {
      nx = -nx; ny = -ny;
    }
    var az = Math.atan2(ny, nx) - 35 * Math.PI / 180, el = 32 * Math.PI / 180;
    return V3(Math.cos(el) * Math.cos(az), Math.cos(el) * Math.sin(az), Math.sin(el));
  }

  function View(D, host) {
    var self = this;
    this.D = D;
    var renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    host.appendChild(renderer.domElement);
    var scene = new THREE.Scene();
    scene.background = new THREE.Color(C.background);
    var camera = new THREE.PerspectiveCamera(38, 1, 0.01, 100);
    camera.up.set(0, 0, 1); // z up; before the controls, which read it once
    this.renderer = renderer; this.scene = scene; this.camera = camera;

    // the arm (a group per link frame), the fixed base parts, the obstacles
    this.groups = D.frames.map(function (name) { var g = new THREE.Group(); g.name = name; scene.add(g); return g; });
    this.armMaterials = (D.shapes || []).map(function (s) {
      var m = solidMaterial(s, 0xb0b6bf);
      m.userData.own = m.color.clone();
      self.groups[s.frame].add(shapeMesh(s, m));
      return m;
    });
    var fixed = new THREE.Group(), obstacles = new THREE.Group();
    (D.base_shapes || []).forEach(function (s) { fixed.add(shapeMesh(s, solidMaterial(s, 0x5a606a))); });
    (D.obstacles || []).forEach(function (s) {
      var mesh = shapeMesh(s, new THREE.MeshStandardMaterial({ color: C.obstacle, metalness: 0, roughness: 0.45,
        transparent: true, opacity: 0.38, depthWrite: false }));
      mesh.renderOrder = 2; obstacles.add(mesh);
      if (s.type !== "sphere") { // crisp outlines for boxes, cylinders and hulls
        var e = new THREE.LineSegments(new THREE.EdgesGeometry(mesh.geometry, 25),
          new THREE.LineBasicMaterial({ color: 0xb02525, transparent: true, opacity: 0.7 }));
        e.position.copy(mesh.position); e.quaternion.copy(mesh.quaternion); e.scale.copy(mesh.scale);
        obstacles.add(e);
      }
    });
    scene.add(fixed, obstacles);

    // the extent of everything over the whole motion: points (the world corners of each mesh's
    // bounding box at some 24 times, and the paths) and their bounding box
    var pts = [], F = D.t.length, k, step = Math.max(1, Math.floor(F / 24));
    var collect = function (root) {
      root.updateMatrixWorld(true);
      root.traverse(function (o) {
        if (!o.isMesh) { return; }
        if (!o.geometry.boundingBox) { o.geometry.computeBoundingBox(); }
        var b = o.geometry.boundingBox;
        for (var c = 0; c < 8; c++) {
          pts.push(V3(c & 1 ? b.max.x : b.min.x, c & 2 ? b.max.y : b.min.y, c & 4 ? b.max.z : b.min.z).applyMatrix4(o.matrixWorld));
        }
      });
    };
    for (k = 0; k < F; k += step) { this.pose(k, 0); this.groups.forEach(collect); }
    this.pose(F - 1, 0); this.groups.forEach(collect); collect(fixed); collect(obstacles);
    var path = (D.desired_path || []).concat(D.tool_path);
    for (k = 0; k < path.length; k += Math.max(1, Math.floor(path.length / 400))) {
      if (Array.isArray(path[k])) { pts.push(V3(path[k][0], path[k][1], path[k][2])); }
    }
    pts = pts.filter(function (v) { return isFinite(v.x + v.y + v.z); });
    var box = new THREE.Box3().setFromPoints(pts);
    if (box.isEmpty()) { box.set(V3(-0.5, -0.5, 0), V3(0.5, 0.5, 1)); }
    this.fitPoints = pts.length ? pts : [box.min.clone(), box.max.clone()];
    var size = box.getSize(V3()), extent = this.extent = Math.max(size.x, size.y, size.z, 0.05);
    var r = Math.min(Math.max(extent * 0.0032, 0.0008), 0.02); // the path tubes' radius

    // the ground grid (the x-y plane) and the world axes
    var gstep = niceStep(extent, 12);
    var half = Math.max(Math.abs(box.min.x), Math.abs(box.max.x), Math.abs(box.min.y), Math.abs(box.max.y), gstep) * 1.15;
    var cells = Math.min(200, 2 * Math.ceil(half / gstep)), grid = new THREE.GridHelper(cells * gstep, cells, C.gridCenter, C.grid);
    grid.rotation.x = Math.PI / 2; scene.add(grid);
    var alen = Math.max(gstep * 2, extent * 0.12), axes = new THREE.AxesHelper(alen);
    axes.material.depthTest = false; axes.material.transparent = true; axes.renderOrder = 5; scene.add(axes);
    [["x", "#d42a2a", 0], ["y", "#1f9d3a", 1], ["z", "#2450d8", 2]].forEach(function (a) {
      var sp = textSprite(a[0], a[1], alen * 0.22); sp.position.setComponent(a[2], alen * 1.12); scene.add(sp);
    });

    // the tool paths, the tool marker (seen through the tool), the closest pair
    var desired = thin(D.desired_path || [], 3000).pts, tp = thin(D.tool_path, 3000);
    var mat = function (color, extra) {
      return new THREE.MeshStandardMaterial(Object.assign({ color: color, metalness: 0, roughness: 0.5 }, extra || {}));
    };
    if (desired.length >= 2) { scene.add(new THREE.Mesh(tubeGeometry(desired, r, 8), mat(C.desired))); }
    this.toolSegUpTo = tp.segUpTo;
    if (tp.pts.length >= 2) { this.actual = new THREE.Mesh(tubeGeometry(tp.pts, r * 1.35, 8), mat(C.actual)); scene.add(this.actual); }
    this.marker = new THREE.Mesh(new THREE.SphereBufferGeometry(r * 3.2, 20, 14), mat(C.tool, { depthTest: false, transparent: true }));
    this.marker.renderOrder = 7; scene.add(this.marker);
    if (D.closest) {
      var cm = new THREE.MeshBasicMaterial({ color: C.closest, depthTest: false, transparent: true });
      this.closestLine = new THREE.Mesh(new THREE.CylinderBufferGeometry(r * 0.7, r * 0.7, 1, 10, 1), cm);
      this.closestEnds = [0, 1].map(function () { return new THREE.Mesh(new THREE.SphereBufferGeometry(r * 1.9, 14, 10), cm); });
      [this.closestLine].concat(this.closestEnds).forEach(function (m) { m.renderOrder = 6; scene.add(m); });
    }

    // lights: sky and ground, a sun from above the front right, a weak fill from the back left
    var sun = new THREE.DirectionalLight(0xffffff, 0.75), fill = new THREE.DirectionalLight(0xffffff, 0.25);
    sun.position.set(0.6, -0.9, 1.6); fill.position.set(-1, 0.8, 0.3);
    scene.add(new THREE.HemisphereLight(0xffffff, 0x8d8a84, 0.75), sun, fill);

    // the camera, framing everything from a 3/4 view, and the orbit controls
    this.home = { target: box.getCenter(V3()), dir: viewDirection(D, extent) };
    camera.near = extent / 500; camera.far = extent * 60;
    var controls = this.controls = new THREE.OrbitControls(camera, renderer.domElement);
    controls.enableKeys = false; // the page's keys step the time
    controls.screenSpacePanning = true;
    controls.addEventListener("change", function () { self.dirty = true; self.wake(); });
    this.shade = !!D.clearance;
    this.resize(); this.resetCamera();
  }
  View.prototype.wake = function () {}; // the page's, once it runs

  View.prototype.resize = function () {
    var host = this.renderer.domElement.parentNode, w = Math.max(host.clientWidth, 1), h = Math.max(host.clientHeight, 1);
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h; this.camera.updateProjectionMatrix(); this.dirty = true;
  };

  // Looks along -home.dir from the nearest distance at which every fit point is in view, clear of
  // the overlays at the bottom (the key), centred on them: a few rounds of fit, then recentre.
  View.prototype.resetCamera = function () {
    var cam = this.camera, h = this.home, H = Math.max(this.renderer.domElement.clientHeight, 100), W = H * cam.aspect;
    var padTop = 14, padBottom = 50, padSide = 14, t = Math.tan(cam.fov * Math.PI / 360);
    var tv = t * (H - padTop - padBottom) / H, th = t * cam.aspect * (W - 2 * padSide) / W, vc = t * (padBottom - padTop) / H;
    var back = h.dir, right = V3().crossVectors(V3(0, 0, 1), back).normalize(), up = V3().crossVectors(back, right);
    var P = this.fitPoints.map(function (p) { var d = p.clone().sub(h.target); return [d.dot(right), d.dot(up), d.dot(back)]; });
    var sx = 0, sy = 0, dist = 0;
    for (var round = 0; round < 6; round++) {
      // the nearest distance with every point inside |u| <= th, -tv <= v - vc <= tv (u, v: x, y over depth)
      dist = 0;
      P.forEach(function (p) {
        var x = p[0] - sx, y = p[1] - sy;
        dist = Math.max(dist, p[2] + Math.max(Math.abs(x) / th, y > 0 ? y / (tv + vc) : -y / (tv - vc)));
      });
      var u0 = Infinity, u1 = -Infinity, v0 = Infinity, v1 = -Infinity;
      P.forEach(function (p) {
        var z = Math.max(dist - p[2], 1e-9), u = (p[0] - sx) / z, v = (p[1] - sy) / z;
        u0 = Math.min(u0, u); u1 = Math.max(u1, u); v0 = Math.min(v0, v); v1 = Math.max(v1, v);
      });
      sx += 0.5 * (u0 + u1) * dist; sy += (0.5 * (v0 + v1) - vc) * dist;
    }
    var target = h.target.clone().addScaledVector(right, sx).addScaledVector(up, sy);
    cam.position.copy(target).addScaledVector(back, Math.max(dist, this.extent * 0.2));
    cam.updateProjectionMatrix();
    this.controls.target.copy(target); this.controls.update(); this.dirty = true;
  };

  // Poses the frame groups at frame i, a fraction a of the way to frame i+1 (a frame missing at
  // one end takes the other's pose; missing at both, it stays where it was).
  View.prototype.pose = function (i, a) {
    var P = this.D.poses, next = P[Math.min(i + 1, P.length - 1)], q0 = new THREE.Quaternion(), q1 = new THREE.Quaternion();
    this.groups.forEach(function (g, l) {
      var p = P[i][l] || next[l], q = next[l] || p;
      if (!p) { return; }
      g.position.set(lerp(p[0], q[0], a), lerp(p[1], q[1], a), lerp(p[2], q[2], a));
      q0.set(p[3], p[4], p[5], p[6]).normalize();
      if (a > 0) { q0.slerp(q1.set(q[3], q[4], q[5], q[6]).normalize(), a); }
      g.quaternion.copy(q0);
    });
  };

  View.prototype.show = function (loc, clearanceColor) {
    var D = this.D, i = loc.i, a = D.t.length > 1 ? loc.a : 0, e = ends(D.tool_path, loc);
    this.pose(i, a);
    this.marker.visible = !!e;
    if (e) { this.marker.position.copy(lerp3(e, -1)); }
    if (this.actual) {
      var seg = this.toolSegUpTo[a > 1 - 1e-9 ? Math.min(i + 1, D.t.length - 1) : i];
      this.actual.geometry.setDrawRange(0, seg * 8 * 6);
      this.actual.visible = seg > 0;
    }
    var shade = this.shade && clearanceColor;
    this.armMaterials.forEach(function (m) { m.color.copy(shade ? clearanceColor : m.userData.own); });
    if (this.closestLine) {
      var c = ends(D.closest, { i: i, a: a }), A = c ? lerp3(c, 0) : V3(), B = c ? lerp3(c, 1) : V3();
      var d = V3().subVectors(B, A), len = d.length(), line = this.closestLine;
      this.closestEnds[0].position.copy(A); this.closestEnds[1].position.copy(B);
      this.closestEnds[0].visible = this.closestEnds[1].visible = !!c;
      line.visible = !!c && len > 1e-9;
      if (line.visible) {
        line.position.copy(A).add(B).multiplyScalar(0.5);
        line.quaternion.setFromUnitVectors(V3(0, 1, 0), d.multiplyScalar(1 / len));
        line.scale.set(1, len, 1);
      }
    }
    this.dirty = true;
  };

  View.prototype.render = function () { this.renderer.render(this.scene, this.camera); this.dirty = false; };

  // ---------------------------------------------------------------- plots -------------------------
  function fmtTick(v, step) {
    var s = v.toFixed(Math.max(0, Math.ceil(-Math.log10(step) - 1e-9)));
    return /^-0\.?0*$/.test(s) ? s.slice(1) : s;
  }

  // One plot: series {values (one per frame), color} against T, dashed limit lines {value, color}.
  // opts: title, note, series, limits, always (values the axis includes), band (shaded below),
  // floorZero (start the axis at 0 when the data are near it).
  function Plot(parent, T, opts) {
    this.T = T; this.o = opts;
    this.box = el("div", "poe-plot");
    this.canvas = this.box.appendChild(el("canvas"));
    this.layer = el("canvas"); // everything but the cursor
    parent.appendChild(this.box);
    var lo = Infinity, hi = -Infinity;
    opts.series.forEach(function (s) { s.values.forEach(function (v) { if (finite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); } }); });
    if (!isFinite(lo)) { lo = -1; hi = 1; }
    (opts.always || []).forEach(function (v) { lo = Math.min(lo, v); hi = Math.max(hi, v); });
    var span = Math.max(hi - lo, 1e-3 * Math.max(Math.abs(lo), Math.abs(hi)), 1e-9);
    // A limit widens the axis only when it is near the data (within one data span beyond them),
    // else the curves would be squashed flat; the title names the others.
    this.limits = (opts.limits || []).filter(function (l) { return l.value >= lo - span && l.value <= hi + span; });
    this.offscale = (opts.limits || []).filter(function (l) { return this.limits.indexOf(l) < 0; }, this);
    this.limits.forEach(function (l) { lo = Math.min(lo, l.value); hi = Math.max(hi, l.value); });
    span = Math.max(hi - lo, 1e-9);
    lo -= 0.06 * span; hi += 0.06 * span;
    if (opts.floorZero && lo > 0 && lo < 0.4 * hi) { lo = 0; }
    this.lo = lo; this.hi = hi;
  }

  Plot.prototype.draw = function () {
    var w = this.box.clientWidth, h = this.box.clientHeight, dpr = window.devicePixelRatio || 1, o = this.o, T = this.T, self = this;
    if (w < 10 || h < 10) { return; }
    var g = this.g = { x0: 50, x1: w - 10, y0: 20, y1: h - 19 };
    [this.canvas, this.layer].forEach(function (c) { c.width = Math.round(w * dpr); c.height = Math.round(h * dpr); });
    var ctx = this.layer.getContext("2d"), t0 = T[0], t1 = T[T.length - 1] > t0 ? T[T.length - 1] : t0 + 1;
    var X = this.X = function (t) { return g.x0 + (t - t0) / (t1 - t0) * (g.x1 - g.x0); };
    var Y = this.Y = function (v) { return g.y1 - (v - self.lo) / (self.hi - self.lo) * (g.y1 - g.y0); };
    var hline = function (y) { ctx.beginPath(); ctx.moveTo(g.x0, y); ctx.lineTo(g.x1, y); ctx.stroke(); };
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.fillStyle = "#fbfcfd"; ctx.fillRect(g.x0, g.y0, g.x1 - g.x0, g.y1 - g.y0);
    ctx.font = "11px " + FONT; ctx.lineWidth = 1;
    var ys = niceStep(this.hi - this.lo, Math.max(2, Math.floor((g.y1 - g.y0) / 28)));
    ctx.textAlign = "right"; ctx.textBaseline = "middle";
    for (var v = Math.ceil(this.lo / ys) * ys; v <= this.hi + 1e-9 * ys; v += ys) {
      ctx.strokeStyle = Math.abs(v) < 1e-9 * ys ? "#aab2bd" : "#e4e8ed";
      hline(Math.round(Y(v)) + 0.5);
      ctx.fillStyle = "#5d6878"; ctx.fillText(fmtTick(v, ys), g.x0 - 5, Y(v));
    }
    var xs = niceStep(t1 - t0, Math.max(2, Math.floor((g.x1 - g.x0) / 55)));
    ctx.textAlign = "center"; ctx.textBaseline = "top"; ctx.strokeStyle = "#e4e8ed";
    for (var t = Math.ceil(t0 / xs) * xs; t <= t1 + 1e-9 * xs; t += xs) {
      var x = Math.round(X(t)) + 0.5;
      ctx.beginPath(); ctx.moveTo(x, g.y0); ctx.lineTo(x, g.y1); ctx.stroke();
      ctx.fillText(fmtTick(t, xs), x, g.y1 + 3);
    }
    ctx.textAlign = "left"; ctx.fillText("t [s]", 4, g.y1 + 3);
    ctx.strokeStyle = "#aab2bd"; ctx.strokeRect(g.x0 + 0.5, g.y0 + 0.5, g.x1 - g.x0 - 1, g.y1 - g.y0 - 1);
    ctx.save();
    ctx.beginPath(); ctx.rect(g.x0, g.y0, g.x1 - g.x0, g.y1 - g.y0); ctx.clip();
    if (o.band != null) { ctx.fillStyle = "rgba(224, 49, 49, 0.09)"; ctx.fillRect(g.x0, Y(o.band), g.x1 - g.x0, g.y1 - Y(o.band)); }
    ctx.setLineDash([5, 4]); ctx.lineWidth = 1.3; ctx.globalAlpha = 0.85;
    this.limits.forEach(function (l) { ctx.strokeStyle = l.color; hline(Math.round(Y(l.value)) + 0.5); });
    ctx.setLineDash([]); ctx.globalAlpha = 1; ctx.lineWidth = 1.6; ctx.lineJoin = "round";
    o.series.forEach(function (s) {
      ctx.strokeStyle = s.color; ctx.beginPath();
      for (var k = 0, pen = false; k < T.length; k++) {
        if (!finite(s.values[k])) { pen = false; continue; }
        ctx[pen ? "lineTo" : "moveTo"](X(T[k]), Y(s.values[k])); pen = true;
      }
      ctx.stroke();
    });
    ctx.restore();
    ctx.textBaseline = "alphabetic"; ctx.font = "600 12px " + FONT; ctx.fillStyle = "#1d2430";
    ctx.fillText(o.title, g.x0, 14);
    var note = [o.note || ""];
    if (this.offscale.length) { // "limits −20, ±60 off scale"
      var mags = {}, names = [], f = function (x) { return String(Number(x.toPrecision(3))); };
      this.offscale.forEach(function (l) { var m = f(Math.abs(l.value)); mags[m] = (mags[m] || "") + (l.value < 0 ? "-" : "+"); });
      Object.keys(mags).sort(function (p, q) { return p - q; }).forEach(function (m) {
        var s = mags[m];
        names.push((s.indexOf("-") < 0 ? "+" : s.indexOf("+") < 0 ? "−" : "±") + m);
      });
      if (names.length > 4) { names = names.slice(0, 2).concat(["…", names[names.length - 1]]); }
      note.push("limit" + (names.length > 1 || names[0].charAt(0) === "±" ? "s " : " ") + names.join(", ") + " off scale");
    }
    ctx.font = "11px " + FONT; ctx.fillStyle = "#5d6878"; ctx.textAlign = "right";
    ctx.fillText(note.filter(Boolean).join(" · "), g.x1, 14);
  };

  Plot.prototype.cursor = function (time, loc) { // the static layer, a line at the time, a dot per curve
    var ctx = this.canvas.getContext("2d"), g = this.g, dpr = window.devicePixelRatio || 1, self = this;
    if (!g) { return; }
    ctx.setTransform(1, 0, 0, 1, 0, 0); ctx.clearRect(0, 0, this.canvas.width, this.canvas.height); ctx.drawImage(this.layer, 0, 0);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    var x = Math.round(this.X(time)) + 0.5;
    ctx.strokeStyle = "#1d2430"; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(x, g.y0); ctx.lineTo(x, g.y1); ctx.stroke();
    this.o.series.forEach(function (s) {
      var v = at(s.values, loc);
      if (!finite(v) || v < self.lo || v > self.hi) { return; }
      ctx.fillStyle = s.color; ctx.strokeStyle = "#ffffff"; ctx.lineWidth = 1.2;
      ctx.beginPath(); ctx.arc(x, self.Y(v), 3.2, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
    });
  };

  // ---------------------------------------------------------------- the page ----------------------
  function fmt(v, d) { // fixed decimals, a space where a minus sign would be, no "-0.00"
    if (!finite(v)) { return " –"; }
    var s = v.toFixed(d);
    if (/^-0\.?0*$/.test(s)) { s = s.slice(1); }
    return s.charAt(0) === "-" ? s : " " + s;
  }
  function rectText(e) { var r = e.getBoundingClientRect(); return [r.left, r.top, r.width, r.height].map(Math.round).join(","); }

  function Page(D) {
    var self = this;
    this.F = validate(D).F; this.n = D.joint_names.length;
    this.D = D; this.T = D.t; this.t0 = D.t[0]; this.tEnd = D.t[D.t.length - 1];
    this.margin = finite(D.margin_m) ? D.margin_m : null;
    this.time = this.t0; this.playing = false; this.speed = 1;
    this.clearColor = new THREE.Color();
    this.header(); this.jointTable(); this.plots = this.makePlots();
    this.view = null;
    if ((body.dataset.poeWebgl = webglAvailable() ? "yes" : "no") === "no") {
      showMessage("WebGL is not available in this browser (or is disabled), so the 3D view cannot be shown. " +
        "The joint table and plots still work. Try another browser or enable hardware acceleration / WebGL.");
    } else {
      this.view = new View(D, $("poe-canvas-host"));
      this.view.wake = function () { self.wake(); };
    }
    this.key(); this.controls();
    // on a resize, redraw at once (a headless browser, say, may run few animation frames)
    var resize = function () {
      if (self.view) { self.view.resize(); }
      self.plots.forEach(function (p) { p.draw(); });
      self.update();
      if (self.view) { self.view.render(); }
      self.noteLayout();
    };
    if (window.ResizeObserver) { var ro = new ResizeObserver(resize); ro.observe($("poe-stage")); ro.observe($("poe-plots")); }
    window.addEventListener("resize", resize);
    this.plots.forEach(function (p) { p.draw(); });
    this.noteLayout();
  }

  Page.prototype.noteLayout = function () {
    body.dataset.poeCanvas = rectText(this.view ? this.view.renderer.domElement : $("poe-stage"));
    body.dataset.poeViewport = window.innerWidth + "," + window.innerHeight;
  };

  Page.prototype.header = function () {
    var D = this.D, facts = $("poe-facts"), parts = [];
    $("poe-title").textContent = D.title || "poe plan";
    function add(label, value, cls) { var s = el("span", cls, label ? label + " " : ""); s.appendChild(el("b", "", value)); parts.push(s); }
    add("robot", D.robot || "?");
    add("method", D.method || "?");
    add("", (D.samples != null ? D.samples : this.F) + " samples");
    add("", (this.tEnd - this.t0).toFixed(3).replace(/\.?0+$/, "") + " s");
    if (D.samples != null && this.F < D.samples) { add("showing", this.F + " of " + D.samples + " samples", "decimated"); }
    if (this.margin != null) { add("margin", (this.margin * 1000).toFixed(0) + " mm"); }
    parts.forEach(function (s, k) { if (k) { facts.appendChild(txt(" · ")); } facts.appendChild(s); });
  };

  Page.prototype.jointTable = function () { // the legend of the plots, with the values at the time shown
    var tab = $("poe-joints"), head = tab.createTHead().insertRow(), tb = tab.createTBody();
    ["", "joint", "θ [rad]", "θ̇ [rad/s]", "τ [N·m]"].forEach(function (h) { head.appendChild(el("th", "", h)); });
    this.cells = this.D.joint_names.map(function (name, j) {
      var r = tb.insertRow(), sw = r.insertCell(), nm = r.insertCell();
      sw.className = "sw"; sw.appendChild(el("i")).style.background = jointColor(j);
      nm.className = "name"; nm.textContent = name; nm.title = name;
      return [r.insertCell(), r.insertCell(), r.insertCell()];
    });
  };

  Page.prototype.makePlots = function () {
    var D = this.D, T = this.T, host = $("poe-plots"), n = this.n, m = this.margin, j;
    function joints(rows) {
      var s = [];
      for (var k = 0; k < n; k++) { s.push({ values: rows.map(function (r) { return r[k]; }), color: jointColor(k) }); }
      return s;
    }
    function limits(keys, sign) { // one line per value: a joint's own in its colour, a shared one grey
      var byValue = {};
      for (var k = 0; k < n; k++) {
        keys.forEach(function (key) {
          var v = limitAt(D, key, k);
          if (v == null) { return; }
          [v].concat(sign ? [-v] : []).forEach(function (x) { (byValue[x.toPrecision(9)] = byValue[x.toPrecision(9)] || []).push([x, k]); });
        });
      }
      return Object.keys(byValue).map(function (key) {
        var g = byValue[key];
        return { value: g[0][0], color: g.length > 1 ? "#6b7380" : jointColor(g[0][1]) };
      });
    }
    var plots = [
      new Plot(host, T, { title: "θ  joint position [rad]", series: joints(D.q), limits: limits(["lower", "upper"], false) }),
      new Plot(host, T, { title: "θ̇  joint velocity [rad/s]", series: joints(D.qd), limits: limits(["velocity"], true), always: [0] }),
      new Plot(host, T, { title: "τ  joint torque [N·m]", series: joints(D.tau), limits: limits(["effort"], true), always: [0] })
    ];
    if (D.clearance) {
      plots.push(new Plot(host, T, { title: "clearance [m]", series: [{ values: D.clearance, color: "#1d2430" }],
        limits: m != null ? [{ value: m, color: "#e03131" }] : [], band: m, always: m != null ? [0, m] : [0], floorZero: true,
        note: (m != null ? "margin " + (m * 1000).toFixed(0) + " mm (dashed) · " : "") + "to the nearest obstacle" }));
      var mi = -1;
      for (j = 0; j < this.F; j++) { if (finite(D.clearance[j]) && (mi < 0 || D.clearance[j] < D.clearance[mi])) { mi = j; } }
      this.minClear = mi < 0 ? "" : "min clearance " + (D.clearance[mi] * 1000).toFixed(1) + " mm at t = " + D.t[mi].toFixed(2) + " s";
    }
    return plots;
  };

  Page.prototype.key = function () { // the colour key of the 3D view
    var k = $("poe-key"), D = this.D;
    var items = [["actual tool path", C.actual, ""], ["tool", C.tool, "dot"]];
    if ((D.desired_path || []).length > 1) { items.unshift(["desired path", C.desired, ""]); }
    if ((D.obstacles || []).length) { items.push(["obstacles", C.obstacle, "blob"]); }
    if (D.closest) { items.push(["closest pair", C.closest, ""]); }
    items.forEach(function (it) {
      var s = k.appendChild(el("span"));
      s.appendChild(el("i", it[2])).style.background = hex(it[1]);
      s.appendChild(txt(it[0]));
    });
    k.hidden = $("poe-hud").hidden = $("poe-help").hidden = !this.view;
  };

  Page.prototype.controls = function () {
    var self = this, slider = $("poe-slider"), shade = $("poe-shade");
    slider.min = String(this.t0); slider.max = String(this.tEnd); slider.disabled = this.F < 2;
    slider.addEventListener("input", function () { self.setPlaying(false); self.setTime(parseFloat(slider.value)); });
    $("poe-play").addEventListener("click", function () { self.setPlaying(!self.playing); });
    $("poe-speed").addEventListener("change", function (e) { self.speed = parseFloat(e.target.value) || 1; });
    $("poe-reset").addEventListener("click", function () { self.view.resetCamera(); });
    $("poe-reset").hidden = !this.view;
    $("poe-shade-label").hidden = !this.D.clearance || !this.view;
    shade.addEventListener("change", function () { self.view.shade = shade.checked; self.dirtyTime = true; self.wake(); });
    window.addEventListener("keydown", function (e) {
      var tag = (e.target && e.target.tagName) || "", T = self.T, loc = locate(T, self.time);
      if (e.ctrlKey || e.metaKey || e.altKey || tag === "SELECT" || tag === "TEXTAREA") { return; }
      if (e.key === " ") {
        if (tag === "BUTTON" || e.target.type === "checkbox") { return; } // their own click does
        self.setPlaying(!self.playing);
      } else if (e.key === "ArrowRight" || e.key === "ArrowLeft") {
        var cur = loc.a > 0.999 ? loc.i + 1 : loc.i, exact = Math.abs(T[cur] - self.time) < 1e-9;
        var k = e.key === "ArrowRight" ? (exact ? cur + 1 : loc.i + 1) : (exact ? cur - 1 : loc.i);
        self.setPlaying(false);
        self.setTime(T[Math.max(0, Math.min(self.F - 1, k))]);
      } else if (e.key === "Home" || e.key === "End") {
        self.setPlaying(false);
        self.setTime(e.key === "Home" ? self.t0 : self.tEnd);
      } else {
        return;
      }
      e.preventDefault();
    });
    window.addEventListener("hashchange", function () { self.applyHash(); });
  };

  Page.prototype.setPlaying = function (on) {
    on = on && this.F > 1;
    if (on && this.time >= this.tEnd - 1e-9) { this.setTime(this.t0); }
    this.playing = on; this.lastNow = null;
    $("poe-play").textContent = on ? "❚❚" : "▶"; $("poe-play").title = (on ? "pause" : "play") + " (space)";
    this.wake();
  };

  Page.prototype.setTime = function (t) {
    if (finite(t)) { this.time = Math.max(this.t0, Math.min(this.tEnd, t)); this.dirtyTime = true; this.wake(); }
  };

  // #t=0 | #t=end | #t=<seconds> [&play]; returns whether the hash said anything
  Page.prototype.applyHash = function () {
    var said = false, play = false, self = this;
    (window.location.hash || "").replace(/^#/, "").split("&").forEach(function (kv) {
      var p = kv.split("="), dec = function (x) { try { return decodeURIComponent(x); } catch (e) { return x; } };
      var k = dec(p[0] || ""), v = dec(p.slice(1).join("="));
      if (k === "t") { said = true; self.setTime(v === "end" ? self.tEnd : v === "start" ? self.t0 : parseFloat(v)); }
      if (k === "play") { said = play = true; }
    });
    if (said) { this.setPlaying(play); }
    return said;
  };

  Page.prototype.update = function () {
    var D = this.D, loc = locate(this.T, this.time), self = this, cl = D.clearance ? at(D.clearance, loc) : null;
    if (cl != null) { // green at >= 2 x margin, through yellow, to red at <= margin (50 mm without one)
      var m = this.margin > 0 ? this.margin : 0.05;
      this.clearColor.setHSL(0.33 * Math.max(0, Math.min(1, (cl - m) / m)), 0.78, 0.47);
    }
    if (this.view) { this.view.show(loc, cl != null ? this.clearColor : null); }
    this.plots.forEach(function (p) { p.cursor(self.time, loc); });
    for (var j = 0; j < this.n; j++) {
      var v = [atRow(D.q, j, loc), atRow(D.qd, j, loc), atRow(D.tau, j, loc)], c = this.cells[j];
      var lo = limitAt(D, "lower", j), hi = limitAt(D, "upper", j), vl = limitAt(D, "velocity", j), ef = limitAt(D, "effort", j);
      var pad = lo != null && hi != null ? 0.02 * (hi - lo) : 0;
      c[0].textContent = fmt(v[0], 3); c[1].textContent = fmt(v[1], 3); c[2].textContent = fmt(v[2], 2);
      c[0].className = (lo != null && v[0] <= lo + pad) || (hi != null && v[0] >= hi - pad) ? "near" : "";
      c[1].className = vl != null && Math.abs(v[1]) >= 0.98 * vl ? "near" : "";
      c[2].className = ef != null && Math.abs(v[2]) >= 0.98 * ef ? "near" : "";
    }
    var shown = this.time.toFixed(3), slider = $("poe-slider");
    $("poe-time").textContent = shown + " / " + this.tEnd.toFixed(3) + " s";
    if (document.activeElement !== slider || this.playing) { slider.value = String(this.time); }
    body.dataset.poeTime = shown;
    if (this.view) {
      this.hud(loc, cl);
      if (!this.playing) { body.dataset.poeHud = rectText($("poe-hud")); }
    }
    this.dirtyTime = false;
  };

  Page.prototype.hud = function (loc, cl) {
    var D = this.D, h = $("poe-hud"), e = ends(D.tool_path, loc), tool = e ? lerp3(e, -1) : null, m = this.margin;
    h.textContent = "";
    h.appendChild(el("div", "big", "t = " + this.time.toFixed(3) + " s"));
    h.appendChild(txt("frame " + Math.min(this.F, loc.i + 1 + Math.round(this.F > 1 ? loc.a : 0)) + " of " + this.F +
      "\ntool " + (tool ? "(" + tool.toArray().map(function (x) { return x.toFixed(3); }).join(", ") + ") m" : "–")));
    if (cl == null) { return; }
    var row = h.appendChild(el("div"));
    row.appendChild(el("span", "chip")).style.background = "#" + this.clearColor.getHexString();
    row.appendChild(txt("clearance " + (cl * 1000).toFixed(1) + " mm" +
      (m == null ? "  (colours for a 50 mm margin)" : cl < m ? "  < margin " + (m * 1000).toFixed(0) + " mm" : "  (margin " + (m * 1000).toFixed(0) + " mm)")));
    var c = D.closest ? ends(D.closest, loc) : null;
    if (c) { h.appendChild(el("div", "", "closest pair " + (lerp3(c, 1).distanceTo(lerp3(c, 0)) * 1000).toFixed(1) + " mm apart (purple line)")); }
    h.appendChild(el("div", "muted", this.minClear));
  };

  Page.prototype.tick = function (now) {
    if (this.playing && this.lastNow != null) { this.setTime(this.time + (now - this.lastNow) / 1000 * this.speed); }
    this.lastNow = now;
    if (this.playing && this.time >= this.tEnd) { this.setPlaying(false); }
    if (this.dirtyTime) { this.update(); }
    if (this.view && this.view.dirty) { this.view.render(); }
  };

  Page.prototype.start = function () {
    if (!this.applyHash()) { this.setPlaying(true); }
    this.update();
    if (this.view) { this.view.render(); }
    if ((body.dataset.poeStatus || "").indexOf("error") !== 0) {
      body.dataset.poeStatus = this.view ? "ready" : "error: WebGL is not available";
    }
    this.started = true;
    if (this.playing) { this.wake(); }
  };

  // Animation frames are asked for only while something changes (playing, a camera move, a new
  // time): a paused page is idle, which also lets a headless browser's virtual clock run ahead.
  Page.prototype.wake = function () {
    var self = this;
    if (this.scheduled || !this.started) { return; }
    this.scheduled = true;
    window.requestAnimationFrame(function (now) {
      self.scheduled = false;
      try { self.tick(now); } catch (e) { fail("frame: " + (e && e.stack || e)); return; }
      if (self.playing) { self.wake(); }
    });
  };

  try {
    if (typeof THREE === "undefined") { throw new Error("three.js did not load"); }
    if (typeof THREE.OrbitControls !== "function") { throw new Error("THREE.OrbitControls did not load"); }
    if (typeof POE_DATA === "undefined") { throw new Error("POE_DATA is missing (the data script failed)"); }
    window.poePage = new Page(POE_DATA);
    window.poePage.start();
  } catch (e) {
    showMessage("This plan could not be shown: " + (e && e.message ? e.message : e));
    $("poe-controls").hidden = true;
    fail((e && e.stack) ? e.stack : String(e));
  }
})();
