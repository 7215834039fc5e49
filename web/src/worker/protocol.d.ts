// The one message protocol between the page and the core worker (handlers.js / client.js).
//   page -> worker: Request              worker -> page: Progress* then exactly one Reply
// Buffers are transferred where the sender gives them up (readTrial's bytes, every reply's typed
// arrays). A reply with `fatal` means the core trapped: the page replaces the worker.
import type {
  AnalysisData, BootstrapMode, CellRow, FitStart, FusionStudyData, FusionStudyOptions, GridCell, JointfitError, KeptTrial, RecordingData,
  ReproductionOptions, SegmentSuggestionData,
  SimulationData, SimulationOptions, TrialData,
} from '../wasm/jointfit.d.mts';

/** estimate()'s request in web/src/lib/jointfit.js: labels or indices, file frame numbers. */
export interface EstimateRequest {
  reference: (string | number)[]; moving: (string | number)[];
  method: string | string[];            // a method, 'all' | 'axes' | 'centres', or a list
  frames?: string | [number, number];   // 'FIRST-LAST' in the file's frame numbers
  atFrame?: number; bootstrap?: number; bootstrapMode?: BootstrapMode;
  accuracy?: number;                    // simulated trials for the expected error (0: none)
  perFrame?: boolean; options?: Record<string, number | boolean | string>;
}

export type Requests = {
  ping: { data: undefined; value: 'ready' };
  /** runs the core's hot paths once on a short simulated trial (the page asks when it is ready) */
  warmUp: { data: undefined; value: 'warm' };
  warmGrid: { data: undefined; value: 'warm' };
  readTrial: { data: { bytes: ArrayBuffer; fileName: string }; value: RecordingData & { fileName: string; gaps: number[] } };
  /** readTrial, keeping the decoded trial in the worker's module (the previous one is released);
   *  trial.xyz is the page's copy to draw with, as float32 (computations use the handle) */
  openTrial: { data: { bytes: ArrayBuffer; fileName: string }; value: Omit<RecordingData, 'trial'> & { trial: Omit<TrialData, 'xyz'> & { xyz: Float32Array; handle: number }; fileName: string; gaps: number[]; handle: number } };
  detectSegments: { data: { trial: TrialData | KeptTrial }; value: SegmentSuggestionData & { referenceLabels: string[]; movingLabels: string[] } };
  /** one method per step (two with accuracy: the method, then its expected error), progress { done, total, stage };
   *  a KeptTrial: all methods in one core call, its progress reported from inside it */
  estimate: { data: { trial: TrialData | KeptTrial; request: EstimateRequest }; value: AnalysisData };
  simulate: { data: { options: SimulationOptions }; value: SimulationData };
  reproductionGrid: { data: undefined; value: { cells: GridCell[]; methods: string[] } };
  reproduceCell: { data: { options: ReproductionOptions; cell: number; begin: number; end: number }; value: Float64Array };
  summariseCell: { data: { cell: number; distances: Float64Array; trials: number }; value: CellRow[] };
  convert: { data: { trial: TrialData; format: 'csv' | 'trc' }; value: string };
  /** the file with virtual markers added (joints: see virtualJoint in lib/session.js) */
  writeVirtualMarkers: { data: { bytes: ArrayBuffer | Uint8Array; fileName: string; joints: object[]; format: 'c3d' | 'trc' | 'csv' };
    value: { bytes: Uint8Array; labels: string[]; missingFrames: Int32Array; frames: number } };
  /** two hip centres of a file compared in its pelvis frame (lib/jointfit.js checkHipCentres) */
  checkHipCentres: { data: { bytes: ArrayBuffer | Uint8Array; fileName: string; right: string; left: string };
    value: { frames: number; right: Float64Array; left: Float64Array; predictedRight: Float64Array; predictedLeft: Float64Array;
      mirrorMm: number; rightFromPredictionMm: number; leftFromPredictionMm: number } };
  /** teaching mode's study of the fusion at one RoM (lib/jointfit.js fusionStudy) */
  fusionStudy: { data: { options: FusionStudyOptions }; value: FusionStudyData };
  fusionStudyRoms: { data: { joint: 'knee' | 'hip' }; value: number[] };
  /** the core's rules the page applies (lib/jointfit.js identityFromFileName, virtualLabels, reproductionCsv) */
  identityFromFileName: { data: { fileName: string }; value: { side: 'left' | 'right' | null; joint: string | null } };
  virtualLabels: { data: { query: { kind: 'axis' | 'centre'; side?: string | null; joint?: string | null; labels?: string[]; movingCopy?: boolean } }; value: string[] };
  reproductionCsv: { data: { rows: CellRow[] }; value: string };
  /** teaching mode: web/src/worker/live-trial.js */
  liveTrial: {
    data: { options: SimulationOptions & { fitStart?: FitStart; planeOffsetMm?: number; biasTrials?: number } };
    value: unknown;
  };
};

export type Request<T extends keyof Requests = keyof Requests> = { id: number; type: T; data: Requests[T]['data'] };
export interface Progress { id: number; type: 'progress'; done: number; total: number; stage?: string }
export type Reply<T extends keyof Requests = keyof Requests> =
  | { id: number; type: 'result'; ok: true; value: Requests[T]['value'] }
  | { id: number; type: 'result'; ok: false; error: JointfitError; fatal?: true };
