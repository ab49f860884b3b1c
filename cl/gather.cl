/* Gathering minibatch rows and history windows from a device-resident dataset:
 * out(i, k*D + d) = data(index(i) - back + k, d) for k < count. Frames outside the data give NaN
 * (never an out-of-bounds read). */
__kernel void crbm_gather(__global const float* data, ulong data_off, ulong data_rows, ulong dim,
                          __global const int* index, ulong index_off, int count, int back,
                          __global float* out, ulong out_off, ulong n) {
  const ulong e = get_global_id(0);
  if (e >= n) return;
  const ulong width = dim * (ulong)count;
  const ulong i = e / width;
  const ulong rest = e - i * width;
  const long k = (long)(rest / dim);
  const ulong d = rest - (ulong)k * dim;
  const long frame = (long)index[index_off + i] - back + k;
  out[out_off + e] = (frame < 0 || frame >= (long)data_rows) ? NAN : data[data_off + (ulong)frame * dim + d];
}
