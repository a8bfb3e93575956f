/* shelfrelay viewer (columns.js): the storage a replay keeps its events in: columns of numbers
 * in typed arrays (`Column`, widening to Float64 when a value does not fit) and a growing list of
 * whole numbers (`IntList`). No page, no trace: replay.js uses them.
 */
(function (sr) {
  "use strict";

  // Columns hold numbers in typed arrays of CHUNK entries each: no copying as they grow, no spare
  // room beyond the last chunk. A column starts with the smallest type its values are expected to
  // fit and turns Float64 the first time one does not (a version 1 trace may name steps up to
  // 10^15): about 21 bytes an event in all.
  const CHUNK_BITS = 16, CHUNK = 1 << CHUNK_BITS, CHUNK_MASK = CHUNK - 1;
  const TYPE_RANGE = new Map([
    [Uint8Array, [0, 255]], [Uint16Array, [0, 65535]], [Int16Array, [-32768, 32767]],
    [Uint32Array, [0, 4294967295]], [Int32Array, [-2147483648, 2147483647]],
  ]);
  class Column {
    constructor(Type) {
      this.Type = Type;
      [this.lo, this.hi] = TYPE_RANGE.get(Type) || [-Infinity, Infinity];
      this.chunks = [];
    }
    set(i, v) {
      const c = i >>> CHUNK_BITS;
      while (c >= this.chunks.length) this.chunks.push(new this.Type(CHUNK));
      if (v > this.hi || v < this.lo) this.widen();
      this.chunks[c][i & CHUNK_MASK] = v;
    }
    get(i) {
      return this.chunks[i >>> CHUNK_BITS][i & CHUNK_MASK];
    }
    widen() {
      this.Type = Float64Array;
      this.lo = -Infinity; this.hi = Infinity;
      this.chunks = this.chunks.map((a) => Float64Array.from(a));
    }
    bytes() {
      return this.chunks.reduce((n, a) => n + a.byteLength, 0);
    }
  }

  /** A growing list of whole numbers (a robot's event indices). */
  class IntList {
    constructor() {
      this.a = new Int32Array(16);
      this.length = 0;
    }
    push(v) {
      if (this.length === this.a.length) {
        const b = new Int32Array(this.a.length * 2);
        b.set(this.a);
        this.a = b;
      }
      this.a[this.length++] = v;
    }
  }

  sr.columns = { Column, IntList };
})(window.shelfrelay = window.shelfrelay || {});
