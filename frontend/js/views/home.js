// Landing page: the campaigns of this service.
import { get } from '../api.js';
import { h, table } from '../dom.js';

export async function render(root) {
  const campaigns = await get('/api/campaigns');
  root.append(
    h('h1', { id: 'title-home' }, 'Campaigns'),
    campaigns.length
      ? table([
        { label: 'Campaign', cell: c => h('a', { href: `#/campaign/${c.id}` }, c.name) },
        { label: 'Records', key: 'n_records', num: true },
        { label: 'Created', cell: c => new Date(c.created_at).toLocaleString() },
      ], campaigns, { id: 'campaign-table' })
      : h('p', {}, 'No campaign yet. ', h('a', { href: '#/upload' }, 'Upload one'), '.'),
  );
}
