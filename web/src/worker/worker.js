// The core worker: the WebAssembly module lives here, so the page never freezes.
import { serve } from './handlers.js';

self.onmessage = serve(self);
