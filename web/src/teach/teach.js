export function mountTeaching(root) { root.textContent = 'teaching mode'; }
