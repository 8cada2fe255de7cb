// The 3D view: the mesh of /api/mesh.bin (u32 V, F, B; V*3 f32 positions
// in mm; F*3 u32 triangles; B*2 u32 boundary edges) with three.js, its
// boundary edges in red, rotated with the mouse (OrbitControls).
import * as THREE from './three.module.min.js';
import { OrbitControls } from './OrbitControls.js';

let view = null;  // {renderer, scene, camera, controls, group}

function setup(container) {
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(container.clientWidth, container.clientHeight);
  container.replaceChildren(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x15171a);
  const camera = new THREE.PerspectiveCamera(35, container.clientWidth / container.clientHeight, 0.1, 1e7);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  camera.add(sun);
  sun.position.set(1, 2, 3);
  scene.add(camera);
  const controls = new OrbitControls(camera, renderer.domElement);
  const group = new THREE.Group();
  scene.add(group);
  const render = () => renderer.render(scene, camera);
  controls.addEventListener('change', render);
  return { renderer, scene, camera, controls, group, render };
}

export function showMesh(container, buffer) {
  if (!view) view = setup(container);
  const header = new Uint32Array(buffer, 0, 3);
  const [nv, nf, nb] = header;
  const positions = new Float32Array(buffer, 12, nv * 3);
  const triangles = new Uint32Array(buffer, 12 + nv * 12, nf * 3);
  const edges = new Uint32Array(buffer, 12 + nv * 12 + nf * 12, nb * 2);

  for (const child of [...view.group.children]) {
    view.group.remove(child);
    child.geometry.dispose();
    child.material.dispose();
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  geometry.setIndex(new THREE.BufferAttribute(triangles, 1));
  geometry.computeVertexNormals();
  const surface = new THREE.Mesh(geometry, new THREE.MeshStandardMaterial({
    color: 0xd8d0c0, roughness: 0.8, side: THREE.DoubleSide,
    polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
  }));
  view.group.add(surface);
  const lineGeometry = new THREE.BufferGeometry();
  lineGeometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  lineGeometry.setIndex(new THREE.BufferAttribute(edges, 1));
  view.group.add(new THREE.LineSegments(lineGeometry, new THREE.LineBasicMaterial({ color: 0xff2020 })));

  geometry.computeBoundingSphere();
  const { center, radius } = geometry.boundingSphere;
  const r = radius > 0 ? radius : 1;
  view.controls.target.copy(center);
  view.camera.position.set(center.x + r * 1.6, center.y + r * 1.2, center.z + r * 2.4);
  view.camera.near = r / 100;
  view.camera.far = r * 100;
  view.camera.updateProjectionMatrix();
  view.controls.update();
  view.render();
}
