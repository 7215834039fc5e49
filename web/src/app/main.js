// Placeholder while the app is rebuilt; replaced in the next commit.
import { CoreWorker } from '../worker/client.js';
const core = new CoreWorker();
document.querySelectorAll('#modes button').forEach((b) => b.addEventListener('click', async () => {
  const teach = b.dataset.mode === 'teach';
  document.getElementById('analyse').hidden = teach;
  document.getElementById('teach').hidden = !teach;
  if (teach) (await import('../teach/teach.js')).mountTeaching(document.getElementById('teach'), { core });
}));
core.call('ping').then((r) => { document.getElementById('status').textContent = r.ok ? 'Ready.' : r.error.message; });
