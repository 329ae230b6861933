// Test client of the shems Foxglove bridge: N clients of the official @foxglove/ws-protocol library on `ws`.
//
//   node client.js URL OUT.json [--clients N] [--keep TOPIC,...] [--max-seconds S]
//
// Each client subscribes to every channel as it is advertised (again after an unadvertise and a new advertise)
// and records the server infos (session ids), status messages, the channels advertised and removed, and per
// topic how many messages came, their timestamps and when the first and the last came (wall ms); client 0
// keeps the bytes (base64) of the messages of the --keep topics.
// Prints "connected N" once every client has its server info, and "advertised TOPIC" and "unadvertised TOPIC" for
// client 0's channels; writes OUT.json and exits when its standard input closes, on SIGTERM, or after
// --max-seconds (default 60).
//
// The SDK's server (foxglove-sdk) accepts only the subprotocol "foxglove.sdk.v1"; FoxgloveClient offers
// FoxgloveClient.SUPPORTED_SUBPROTOCOL ("foxglove.websocket.v1", refused with HTTP 400) only when it opens the
// socket itself, so the socket is opened here with the SDK's subprotocol and handed to it.
"use strict";
const fs = require("fs");
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");

const SUBPROTOCOL = "foxglove.sdk.v1";
const [url, out, ...rest] = process.argv.slice(2);
const option = (name, fallback) => {
  const i = rest.indexOf(name);
  return i >= 0 ? rest[i + 1] : fallback;
};
const count = Number(option("--clients", "1"));
const keep = new Set(option("--keep", "").split(",").filter(Boolean));
const maxSeconds = Number(option("--max-seconds", "60"));

const records = [];
let connected = 0;
for (let n = 0; n < count; n++) {
  const record = { serverInfo: [], status: [], resubscribed: [], advertised: [], unadvertised: [], errors: [], messages: {}, closed: null };
  records.push(record);
  const ws = new WebSocket(url, [SUBPROTOCOL]);
  ws.on("unexpected-response", (_req, res) => record.errors.push(`HTTP ${res.statusCode}`));
  const client = new FoxgloveClient({ ws });
  const topics = new Map(); // subscription id -> topic
  client.on("error", (error) => record.errors.push(String(error && error.message)));
  client.on("close", (event) => (record.closed = event.code));
  client.on("serverInfo", (info) => {
    if (record.serverInfo.length === 0 && ++connected === count) console.log(`connected ${count}`);
    record.serverInfo.push({ sessionId: info.sessionId, name: info.name, at: record.advertised.length });
  });
  client.on("status", (status) => {
    record.status.push(status.message);
    // foxglove-sdk 0.30.3 sends a channel's advertisement before it enters the client's channel map
    // (advertise_channels in connected_client.rs), so a subscription that comes back at once may be refused as
    // "Unknown channel ID": subscribe again, once the channel is still advertised.
    const refused = /^Unknown channel ID: (\d+)$/.exec(status.message);
    const channel = refused && record.advertised.findLast((c) => c.id === Number(refused[1]));
    if (channel && !record.unadvertised.includes(channel.id)) {
      record.resubscribed.push(channel.topic);
      setTimeout(() => topics.set(client.subscribe(channel.id), channel.topic), 20);
    }
  });
  client.on("advertise", (channels) => {
    for (const channel of channels) {
      record.advertised.push(channel);
      if (n === 0) console.log(`advertised ${channel.topic}`);
      topics.set(client.subscribe(channel.id), channel.topic);
    }
  });
  client.on("unadvertise", (ids) => {
    record.unadvertised.push(...ids);
    if (n === 0) {
      for (const id of ids) console.log(`unadvertised ${record.advertised.findLast((c) => c.id === id)?.topic}`);
    }
  });
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const topic = topics.get(subscriptionId);
    const now = performance.now();
    const entry = (record.messages[topic] ??= { count: 0, timestamps: [], data: [], firstMs: now, lastMs: now });
    entry.count++;
    entry.lastMs = now;
    entry.timestamps.push(timestamp.toString());
    if (n === 0 && keep.has(topic)) {
      entry.data.push(Buffer.from(data.buffer, data.byteOffset, data.byteLength).toString("base64"));
    }
  });
}

let done = false;
function finish() {
  if (done) return;
  done = true;
  fs.writeFileSync(out, JSON.stringify({ clients: records }));
  process.exit(0);
}
process.stdin.on("end", finish);
process.stdin.resume();
process.on("SIGTERM", finish);
setTimeout(finish, maxSeconds * 1000);
