// The few three.js classes the README's recipe uses, declared as three.js declares them
// (simplified): the type check is about delmesh's side of the recipe, without installing
// three.js.
declare module 'three' {
  type TypedArray = Float32Array | Float64Array | Uint32Array | Uint16Array | Int32Array | Uint8Array;
  export class BufferAttribute {
    constructor(array: TypedArray, itemSize: number);
    array: TypedArray;
  }
  export class BufferGeometry {
    setAttribute(name: string, attribute: BufferAttribute): this;
    getAttribute(name: string): BufferAttribute;
    setIndex(index: BufferAttribute | null): this;
    getIndex(): BufferAttribute | null;
    addGroup(start: number, count: number, materialIndex?: number): void;
  }
  export class Color {
    setHSL(h: number, s: number, l: number): this;
  }
  export class MeshStandardMaterial {
    constructor(parameters?: { color?: Color });
  }
  export class Mesh {
    constructor(geometry?: BufferGeometry, material?: MeshStandardMaterial | MeshStandardMaterial[]);
    geometry: BufferGeometry;
  }
  export class Scene {
    add(object: Mesh): this;
  }
}
