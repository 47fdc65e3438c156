// The node-mavlink side of the peer test (tests/validation/test_mavlink_peer.py):
//   node mavlink_peer.cjs recv PORT COUNT   decode COUNT messages from UDP, print JSON lines
//   node mavlink_peer.cjs send PORT         send the reference messages to 127.0.0.1:PORT
const dgram = require('dgram')
const { PassThrough } = require('stream')
const m = require('node-mavlink')

const REGISTRY = { ...m.minimal.REGISTRY, ...m.common.REGISTRY }
const snake = (s) => s.replace(/^_/, '').replace(/[A-Z]/g, (c) => '_' + c.toLowerCase())

function plain(data, fields) {
  const out = {}
  for (const f of fields) {
    let v = data[f.name]
    if (typeof v === 'bigint') v = Number(v)
    if (typeof v === 'string') v = v.replace(/\0+$/, '')
    out[snake(f.name)] = v
  }
  return out
}

function recv(port, count) {
  const sock = dgram.createSocket('udp4')
  const pipe = new PassThrough()
  const reader = pipe.pipe(new m.MavLinkPacketSplitter()).pipe(new m.MavLinkPacketParser())
  let got = 0
  reader.on('data', (packet) => {
    const clazz = REGISTRY[packet.header.msgid]
    if (!clazz) return
    const data = packet.protocol.data(packet.payload, clazz)
    console.log(JSON.stringify({ msgid: packet.header.msgid, ...plain(data, clazz.FIELDS) }))
    if (++got >= count) process.exit(0)
  })
  sock.on('message', (msg) => pipe.write(msg))
  sock.bind(port, '127.0.0.1', () => console.log(JSON.stringify({ ready: true })))
  setTimeout(() => { console.error('timeout after ' + got); process.exit(1) }, 20000)
}

async function send(port) {
  const sock = dgram.createSocket('udp4')
  const proto = new m.MavLinkProtocolV2(1, 1)
  const msgs = []
  const hb = new m.minimal.Heartbeat()
  Object.assign(hb, { customMode: 4, type: 2, autopilot: 3, baseMode: 81, systemStatus: 4, mavlinkVersion: 3 })
  msgs.push(hb)
  const a = new m.common.Attitude()
  Object.assign(a, { timeBootMs: 1000, roll: 0.25, pitch: -0.5, yaw: 1.5, rollspeed: 0.125, pitchspeed: -0.0625, yawspeed: 2.0 })
  msgs.push(a)
  const l = new m.common.LocalPositionNed()
  Object.assign(l, { timeBootMs: 2000, x: 1.5, y: -2.25, z: -10, vx: 0.5, vy: 0.75, vz: -0.125 })
  msgs.push(l)
  const s = new m.common.SetAttitudeTarget()
  Object.assign(s, { timeBootMs: 3000, q: [0.5, 0.5, 0.5, 0.5], bodyRollRate: 0, bodyPitchRate: 0, bodyYawRate: 0,
    thrust: 0.625, targetSystem: 1, targetComponent: 1, typeMask: 7, thrustBody: [0, 0, 0] })
  msgs.push(s)
  const t = new m.common.AttitudeTarget()
  Object.assign(t, { timeBootMs: 4000, q: [0.5, -0.5, 0.5, -0.5], bodyRollRate: 0.25, bodyPitchRate: 0.5,
    bodyYawRate: 0.75, thrust: 0.375, typeMask: 7 })
  msgs.push(t)
  const c = new m.common.CommandLong()
  Object.assign(c, { _param1: 0.5, _param2: 1.0, _param3: 1.5, _param4: 2.0, _param5: 2.5, _param6: 3.0, _param7: 3.5,
    command: 400, targetSystem: 1, targetComponent: 1, confirmation: 0 })
  msgs.push(c)
  const ack = new m.common.CommandAck()
  Object.assign(ack, { command: 400, result: 0, progress: 100, resultParam2: -5, targetSystem: 255, targetComponent: 190 })
  msgs.push(ack)
  const st = new m.common.StatusText()
  Object.assign(st, { severity: 6, text: 'slung peer test', id: 0, chunkSeq: 0 })
  msgs.push(st)
  const nv = new m.common.NamedValueFloat()
  Object.assign(nv, { timeBootMs: 5000, value: 0.1875, name: 'theta_L' })
  msgs.push(nv)
  const d = new m.common.DebugVect()
  Object.assign(d, { timeUsec: BigInt(123456789), x: 0.25, y: -0.125, z: 0, name: 'LOAD_ANG' })
  msgs.push(d)
  let seq = 0
  for (const msg of msgs) {
    const buf = proto.serialize(msg, seq++)
    await new Promise((resolve) => sock.send(buf, port, '127.0.0.1', resolve))
    await new Promise((resolve) => setTimeout(resolve, 2))
  }
  sock.close()
}

const [mode, port, count] = process.argv.slice(2)
if (mode === 'recv') recv(Number(port), Number(count))
else if (mode === 'send') send(Number(port))
else { console.error('usage: recv PORT COUNT | send PORT'); process.exit(2) }
