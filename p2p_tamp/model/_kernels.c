/* Inference kernels for the PointConv encoder (p2p_tamp.model.encoder), one thread each, with
   the GIL released. More threads did not pay, with the rows split evenly or taken from a shared
   counter: right after torch's parallel ops, torch's OpenMP workers still spin on the other
   core.

   smallest(keys, n, k, out): keys holds rows of n int32 values (the bit patterns of
   non-negative float32 squared distances, which order as the floats do); out receives, per row,
   the int64 column indices of its k smallest keys in ascending (key, index) order, so ties go to
   the lower index. Rows go LANES at a time, one row per vector lane, so the work is branch-free
   vector code:
   1. a bucket holding each row's k-th smallest key, by a bitwise binary search (15 counts);
   2. bit masks of the keys below the bucket and inside it;
   3. per row, the keys below, then the bucket's smallest in (key, index) order up to k, each
      placed by its rank among the k.
   About 0.3 µs per row of 128 on the dev machine, against 1.2 µs of one thread in torch.topk
   (nth_element per row), the encoder's costliest op.

   grouped_conv(points, centres, neighbours, weights, out, B, n, s, K, C): PointConv's
   density-weighted convolution with its input gathered on the fly, see the function. */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <string.h>

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
/* One build for any x86-64: gcc emits AVX-512, AVX2 and baseline copies and picks at load. */
#define VECTOR_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define VECTOR_CLONES
#endif

#define LANES 16

typedef float v16f __attribute__((vector_size(64)));
typedef int32_t v16i __attribute__((vector_size(64)));
#define MAX_N 256
#define WORDS (MAX_N / 64)

/* The search stops at this bit: the last bits only split the few keys (usually just the k-th
   smallest itself) in a bucket 2^16 patterns wide (0.8 % of the value), which the per-row step
   orders exactly. Halves the vector work. */
#define STOP_BIT 16

/* Step 1 over a block transposed to (n, LANES): per lane, the largest multiple r of 2^STOP_BIT
   with fewer than k keys below r, so the k-th smallest key is in [r, r + 2^STOP_BIT). */
VECTOR_CLONES
static void bucket_start(const int32_t *block, Py_ssize_t n, Py_ssize_t k, int32_t *start) {
    int32_t result[LANES] = {0};
    for (int bit = 30; bit >= STOP_BIT; --bit) {
        int32_t trial[LANES], below[LANES];
        for (int r = 0; r < LANES; ++r) {
            trial[r] = result[r] | (int32_t)(1u << bit);
            below[r] = 0;
        }
        for (Py_ssize_t j = 0; j < n; ++j) {
            for (int r = 0; r < LANES; ++r) below[r] += block[j * LANES + r] < trial[r];
        }
        for (int r = 0; r < LANES; ++r) result[r] = below[r] < k ? trial[r] : result[r];
    }
    memcpy(start, result, sizeof result);
}

/* Step 2: bit j of less[w][r] / inside[w][r] (j = 64 w + bit) says key j of lane r is below /
   inside that lane's bucket. */
VECTOR_CLONES
static void bucket_masks(const int32_t *block, Py_ssize_t n, const int32_t *start,
                         uint64_t less[WORDS][LANES], uint64_t inside[WORDS][LANES]) {
    memset(less, 0, sizeof(uint64_t) * WORDS * LANES);
    memset(inside, 0, sizeof(uint64_t) * WORDS * LANES);
    for (Py_ssize_t j = 0; j < n; ++j) {
        const Py_ssize_t word = j >> 6;
        const int bit = (int)(j & 63);
        for (int r = 0; r < LANES; ++r) {
            /* unsigned: the top bucket's end, 2^31, does not fit an int32 */
            const uint32_t offset = (uint32_t)block[j * LANES + r] - (uint32_t)start[r];
            less[word][r] |= (uint64_t)(block[j * LANES + r] < start[r]) << bit;
            inside[word][r] |= (uint64_t)(offset < (1u << STOP_BIT)) << bit;
        }
    }
}

/* Step 3 for one row: the k chosen (key, column) pairs, in column order, go to their rank. */
VECTOR_CLONES
static void place_by_rank(const int32_t *chosen_key, const int32_t *chosen_column, Py_ssize_t k,
                          int64_t *index) {
    for (Py_ssize_t a = 0; a < k; ++a) {
        const int32_t value = chosen_key[a];
        Py_ssize_t rank = 0;
        for (Py_ssize_t b = 0; b < k; ++b) {
            rank += (chosen_key[b] < value) | ((chosen_key[b] == value) & (b < a));
        }
        index[rank] = chosen_column[a];
    }
}

/* Rows [first, first + count) with count <= LANES; missing lanes repeat the last row. */
static void select_block(const int32_t *keys, int64_t *out, Py_ssize_t first, Py_ssize_t count,
                         Py_ssize_t n, Py_ssize_t k) {
    int32_t block[MAX_N * LANES], start[LANES];
    uint64_t less[WORDS][LANES], inside[WORDS][LANES];
    for (int r = 0; r < LANES; ++r) {
        const int32_t *key = keys + (first + (r < count ? r : count - 1)) * n;
        for (Py_ssize_t j = 0; j < n; ++j) block[j * LANES + r] = key[j];
    }
    bucket_start(block, n, k, start);
    bucket_masks(block, n, start, less, inside);
    const Py_ssize_t words = (n + 63) >> 6;
    for (Py_ssize_t r = 0; r < count; ++r) {
        const int32_t *key = keys + (first + r) * n;
        int32_t chosen_key[MAX_N], chosen_column[MAX_N], bucket_key[MAX_N], bucket_column[MAX_N];
        Py_ssize_t chosen = 0, in_bucket = 0;
        for (Py_ssize_t w = 0; w < words; ++w) {
            for (uint64_t bits = less[w][r]; bits; bits &= bits - 1) {
                const Py_ssize_t column = (w << 6) + __builtin_ctzll(bits);
                chosen_key[chosen] = key[column];
                chosen_column[chosen++] = (int32_t)column;
            }
            /* the bucket in (key, column) order: a stable insertion sort, as columns rise */
            for (uint64_t bits = inside[w][r]; bits; bits &= bits - 1) {
                const Py_ssize_t column = (w << 6) + __builtin_ctzll(bits);
                Py_ssize_t at = in_bucket++;
                for (; at > 0 && bucket_key[at - 1] > key[column]; --at) {
                    bucket_key[at] = bucket_key[at - 1];
                    bucket_column[at] = bucket_column[at - 1];
                }
                bucket_key[at] = key[column];
                bucket_column[at] = (int32_t)column;
            }
        }
        /* fewer than k below the bucket, at least k up to its end */
        for (Py_ssize_t b = 0; chosen < k; ++b) {
            chosen_key[chosen] = bucket_key[b];
            chosen_column[chosen++] = bucket_column[b];
        }
        place_by_rank(chosen_key, chosen_column, k, out + (first + r) * k);
    }
}

/* a * b * c * d bytes, or -1 where the product overflows (no buffer has that length, so a size
   check against it fails cleanly instead of wrapping to a small, matching number). */
static Py_ssize_t product(Py_ssize_t a, Py_ssize_t b, Py_ssize_t c, Py_ssize_t d) {
    Py_ssize_t ab, abc, abcd;
    if (__builtin_mul_overflow(a, b, &ab) || __builtin_mul_overflow(ab, c, &abc) ||
        __builtin_mul_overflow(abc, d, &abcd)) {
        return -1;
    }
    return abcd;
}

static PyObject *smallest(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer keys, out;
    Py_ssize_t n, k;
    if (!PyArg_ParseTuple(args, "y*nnw*", &keys, &n, &k, &out)) {
        return NULL;
    }
    PyObject *result = NULL;
    if (n < 1 || n > MAX_N || k < 1 || k > n) {
        PyErr_Format(PyExc_ValueError, "need 1 <= k <= n <= %d, got n=%zd, k=%zd", MAX_N, n, k);
        goto done;
    }
    const Py_ssize_t row_bytes = n * (Py_ssize_t)sizeof(int32_t);
    if (keys.len % row_bytes != 0) {
        PyErr_SetString(PyExc_ValueError, "keys must hold whole rows of n int32 values");
        goto done;
    }
    const Py_ssize_t rows = keys.len / row_bytes;
    if (out.len != product(rows, k, (Py_ssize_t)sizeof(int64_t), 1)) {
        PyErr_SetString(PyExc_ValueError, "out must hold rows x k int64 values");
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t row = 0; row < rows; row += LANES) {
        select_block(keys.buf, out.buf, row, rows - row < LANES ? rows - row : LANES, n, k);
    }
    Py_END_ALLOW_THREADS
    result = Py_None;
    Py_INCREF(result);
done:
    PyBuffer_Release(&keys);
    PyBuffer_Release(&out);
    return result;
}

/* One centre: out[w][c] = sum over k of weight[k][w] * relu(points[neighbour[k]][c] - centre[c]),
   for channels in blocks of 16: 16 accumulators (one per w), each a vector over the block's
   channels, so every multiply-add takes its weight straight from memory as a broadcast. */
VECTOR_CLONES
static void conv_centre(const float *points, const float *centre, const int64_t *neighbour,
                        const float *weight, float *out, Py_ssize_t k, Py_ssize_t channels) {
    for (Py_ssize_t block = 0; block < channels; block += 16) {
        v16f acc[16];
        memset(acc, 0, sizeof acc);
        v16f q;
        memcpy(&q, centre + block, sizeof q);
        for (Py_ssize_t j = 0; j < k; ++j) {
            v16f h;
            memcpy(&h, points + neighbour[j] * channels + block, sizeof h);
            h -= q;
            h = (v16f)((v16i)h & (h > 0.0f)); /* relu: the compare is all ones where h > 0 */
            const float *w = weight + j * 16;
            for (int o = 0; o < 16; ++o) acc[o] += h * w[o];
        }
        for (int o = 0; o < 16; ++o) memcpy(out + o * channels + block, &acc[o], sizeof acc[o]);
    }
}

/* grouped_conv(points, centres, neighbours, weights, out, B, n, s, K, C), all C-contiguous:
   points (B, n, C) float32: the first MLP layer's normalised output per input point;
   centres (B, s, C) float32: the per-centre term subtracted from each gathered row;
   neighbours (B, s, K) int64: indices into each cloud's n points;
   weights (B, s, K, 16) float32: the kernel weights (weightnet x densitynet);
   out (B, s, 16, C) float32 receives sum_k weights[b, i, k] (outer product)
   relu(points[b, neighbours[b, i, k]] - centres[b, i]), for C a multiple of 16. The gathered (B, s, K, C) rows are
   never stored: in torch, gather, subtract, relu and a batched matmul of C x K by K x 16
   matrices each pass over them in memory. */
static PyObject *grouped_conv(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer points, centres, neighbours, weights, out;
    Py_ssize_t batch, n, s, k, channels;
    if (!PyArg_ParseTuple(args, "y*y*y*y*w*nnnnn", &points, &centres, &neighbours, &weights,
                          &out, &batch, &n, &s, &k, &channels)) {
        return NULL;
    }
    PyObject *result = NULL;
    const Py_ssize_t f = (Py_ssize_t)sizeof(float);
    if (batch < 0 || n < 1 || s < 1 || k < 1 || channels < 16 || channels % 16 != 0) {
        PyErr_SetString(PyExc_ValueError, "need B >= 0, n, s, K >= 1 and C a multiple of 16");
        goto done;
    }
    const Py_ssize_t centre_bytes = product(batch, s, channels, f);
    if (points.len != product(batch, n, channels, f) || centres.len != centre_bytes ||
        neighbours.len != product(batch, s, k, (Py_ssize_t)sizeof(int64_t)) ||
        weights.len != product(batch, s, k, 16 * f) || out.len != product(centre_bytes, 16, 1, 1)) {
        PyErr_SetString(PyExc_ValueError,
                        "sizes must be points (B, n, C), centres (B, s, C), neighbours (B, s, K), "
                        "weights (B, s, K, 16), out (B, s, 16, C)");
        goto done;
    }
    const Py_ssize_t indices = batch * s * k;
    const int64_t *index = neighbours.buf;
    for (Py_ssize_t i = 0; i < indices; ++i) {
        if (index[i] < 0 || index[i] >= n) {
            PyErr_SetString(PyExc_IndexError, "neighbour index out of range");
            goto done;
        }
    }
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t b = 0; b < batch; ++b) {
        const float *cloud = (const float *)points.buf + b * n * channels;
        for (Py_ssize_t i = 0; i < s; ++i) {
            const Py_ssize_t centre = b * s + i;
            conv_centre(cloud, (const float *)centres.buf + centre * channels, index + centre * k,
                        (const float *)weights.buf + centre * k * 16,
                        (float *)out.buf + centre * channels * 16, k, channels);
        }
    }
    Py_END_ALLOW_THREADS
    result = Py_None;
    Py_INCREF(result);
done:
    PyBuffer_Release(&points);
    PyBuffer_Release(&centres);
    PyBuffer_Release(&neighbours);
    PyBuffer_Release(&weights);
    PyBuffer_Release(&out);
    return result;
}

static PyMethodDef methods[] = {
    {"smallest", smallest, METH_VARARGS,
     "smallest(keys, n, k, out): per row of n int32 keys, the int64 indices of the k "
     "smallest in ascending (key, index) order, written to out."},
    {"grouped_conv", grouped_conv, METH_VARARGS,
     "grouped_conv(points, centres, neighbours, weights, out, B, n, s, K, C): PointConv's "
     "convolution over gathered neighbours, written to out (B, s, 16, C)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_kernels", NULL, -1, methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__kernels(void) { return PyModule_Create(&module); }
