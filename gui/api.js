// The page's side of the JSON API of pbd serve (apps/serve_api.h): requests, the
// server-sent-event stream, and what the server last said (robot model, state,
// reachability). Nothing here touches the DOM or three.js; failures are handed to the
// reporter the page installs (setErrorReporter).
const token = new URLSearchParams(location.search).get('token');
export const withToken = (url) => (token ? url + (url.includes('?') ? '&' : '?') + 'token=' + encodeURIComponent(token) : url);

// The latest the server said: GET /api/robot/model, the "state" document, GET /api/reachability.
export const server = { model: null, state: null, reach: null };

let report = () => {};
// reporter(message or '' when the request succeeded, spoken): `spoken` is true when the
// refusal also arrives as a "response" event (the robot says it), so the page need not log it twice.
export function setErrorReporter(reporter) { report = reporter; }

export async function api(method, path, body) {
  const res = await fetch(withToken(path), {
    method, headers: { 'Content-Type': 'application/json' }, body: body === undefined ? undefined : JSON.stringify(body),
  });
  const data = await res.json().catch(() => ({ error: 'reply of ' + path + ' is not JSON' }));
  if (!res.ok) report(data.error || ('HTTP ' + res.status), !!data.sentence);
  else report('', false);
  return { ok: res.ok, status: res.status, data };
}

// One EventSource on /api/events; handlers: {type: (parsed data) => ...}.
export function subscribe(handlers) {
  const events = new EventSource(withToken('/api/events'));
  for (const [type, handle] of Object.entries(handlers)) events.addEventListener(type, (e) => handle(JSON.parse(e.data)));
  return events;
}

// GET /api/reachability for the current state into server.reach; resolves to false when a
// newer call was made meanwhile (its answer is then the one that counts). The older call's
// request is aborted, and the server does not compute one that a newer one of this page
// overtook (apps/serve_preview.h). An answer planned for another state version than the one drawn
// is not kept: the state it belongs to brings its own call.
let reachRequest = 0;
let reachAbort = null;
// This page's id for the server: its newer request supersedes only this page's older ones,
// never another browser's.
const clientId = (crypto.randomUUID ? crypto.randomUUID() : Math.random().toString(36).slice(2)).slice(0, 64);
// Called when a new state is drawn: the reachability of an older state is not drawn with
// it (its grippers, red moves and arm preview are of the action before the change); the
// panel says it is not known until the new state's own answer arrives.
export function forgetStaleReachability() {
  if (server.reach && server.state && server.reach.version !== server.state.version) server.reach = null;
}
export async function refreshReachability() {
  const mine = ++reachRequest;
  if (reachAbort) reachAbort.abort();
  reachAbort = null;
  const s = server.state;
  if (!s || !s.current_action || !s.current_action.steps.length || s.executing) {
    server.reach = null;
    return true;
  }
  const abort = new AbortController();
  reachAbort = abort;
  let res = null, reach = null;
  try {
    res = await fetch(withToken('/api/reachability?client=' + encodeURIComponent(clientId)), { signal: abort.signal });
    reach = res.ok ? await res.json() : null;
  } catch (e) {
    if (e.name === 'AbortError') return false;
    throw e;
  }
  if (mine !== reachRequest) return false;
  reachAbort = null;
  server.reach = reach && reach.version === server.state.version ? reach : null;
  return true;
}
